// Benchmark inputs: a realistic side-scan mission captured once, then replayed into .auv files of any
// length, and the small helpers every benchmark program shares. Not part of the library.
//
// The mission is auvkit::testing::write_sample_log (2 channels x 4096 16-bit samples at 10 Hz, depth at
// 5 Hz, fixes at 1 Hz): ~16.6 kB of protobuf per ping, 164 kB/s of sonar samples. Generating the speckle
// costs far more than writing it, so a `unique_s` stretch of mission is generated once and replayed with
// its log times shifted by the stretch's length until the file is long enough. A 4 MiB chunk holds about
// 25 s of mission, so with unique_s >= 60 no chunk sees a repeat and compression ratios stay those of the
// real signal. Message payloads keep their original stamp_ns; only the MCAP log times advance.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/io.h"
#include "log/records.h"
#include "log/writer.h"

namespace auvkit::bench {

// The sonar's own data rate: 2 channels x 4096 samples x 2 bytes x 10 Hz.
inline constexpr double kSensorBytesPerSecond = 2.0 * 4096 * 2 * 10;

struct Mission {
  struct ChannelDef {
    uint16_t schema_index = 0;  // into schemas, + 1 (0: no schema)
    std::string topic;
    std::string message_encoding;
    std::map<std::string, std::string> metadata;
  };
  struct RecordedMessage {
    uint16_t channel_index = 0;  // into channels
    uint64_t log_time_ns = 0;
    uint64_t publish_time_ns = 0;
    std::vector<std::byte> data;
  };
  std::vector<log::Schema> schemas;
  std::vector<ChannelDef> channels;
  std::vector<log::Metadata> metadata;
  std::vector<RecordedMessage> messages;
  uint64_t period_ns = 0;      // the captured stretch's length: the replay's time shift per cycle
  uint64_t payload_bytes = 0;  // sum of message sizes
  uint64_t start_ns = 0;
};

// Generates `unique_s` seconds of the sample mission (in memory) and captures its records.
Mission capture_mission(double unique_s);

struct ReplayLimit {
  std::optional<double> mission_s;     // stop before the first message at or after this much mission time
  std::optional<uint64_t> file_bytes;  // or once the file (so far) reaches this size
};

struct ReplayResult {
  uint64_t messages = 0;
  uint64_t payload_bytes = 0;
  uint64_t file_bytes = 0;
  double mission_s = 0;  // span of log time written
  uint64_t start_ns = 0;
  uint64_t end_ns = 0;  // last message's log time
};

// Writes the mission's schemas, channels and metadata, then its messages cycle after cycle until `limit`
// (at least one message), and closes the writer. Does not commit the sink.
ReplayResult replay_mission(const Mission& mission, core::ByteSink& sink, const log::WriterOptions& options,
                            const ReplayLimit& limit);

// "none", "lz4", "zstd" (the file name stem the benchmarks use, unlike compression_name's "").
std::string compression_label(log::Compression compression);

// A sink that counts and discards: measures the writer's own cost, not the disk's.
class NullSink final : public core::ByteSink {
 public:
  void write(const void*, size_t size) override { position_ += size; }
  uint64_t position() const override { return position_; }
  std::string name() const override { return "<null>"; }

 private:
  uint64_t position_ = 0;
};

// Reads every byte of `bytes` (XOR of 8-byte words) so that a reader's output cannot go unread; the
// result is returned so the compiler cannot drop the loads.
uint64_t touch(std::span<const std::byte> bytes);

// "--name value" and "--name=value" pairs, and positional arguments, for the benchmark programs'
// small command lines. Throws std::invalid_argument naming a flag not in `known` or missing its value.
struct Flags {
  std::map<std::string, std::string> values;
  std::vector<std::string> positional;
  std::string get(const std::string& name, const std::string& fallback) const;
  double get_double(const std::string& name, double fallback) const;
};
Flags parse_flags(int argc, char** argv, const std::vector<std::string>& known);

// A JSON string literal (for the one-line JSON results the programs print).
std::string json_string(const std::string& text);

// The process's peak resident set (VmHWM of /proc/self/status) in kB, 0 when unavailable.
uint64_t peak_rss_kb();

}  // namespace auvkit::bench
