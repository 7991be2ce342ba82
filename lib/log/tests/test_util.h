// Helpers shared by the lib/log tests: realistic generated files, message capture, an independent
// top-level record walker (so tests do not trust the reader they are testing to tell them where records
// are), and the conformance JSON dump.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "log/mcap.h"

namespace auvkit::log::testing {

std::vector<std::byte> to_bytes(std::string_view text);

// A message as the tests compare them: by topic (ids may be renumbered by recover), not by pointer.
struct CapturedMessage {
  std::string topic;
  uint32_t sequence = 0;
  uint64_t log_time = 0;
  uint64_t publish_time = 0;
  std::vector<std::byte> data;
  uint64_t offset = 0;  // not compared: where the reader found it
  bool operator==(const CapturedMessage& o) const {
    return topic == o.topic && sequence == o.sequence && log_time == o.log_time &&
           publish_time == o.publish_time && data == o.data;
  }
};
void PrintTo(const CapturedMessage& m, std::ostream* os);
CapturedMessage capture(const MessageView& view);

struct StreamResult {
  std::vector<CapturedMessage> messages;
  std::optional<Damage> damage;
  bool complete = false;
  bool threw = false;  // the constructor threw InputError (bad or truncated magic)
};
// Reads every message with StreamReader; `seekable` false emulates a pipe.
StreamResult read_stream(std::span<const std::byte> file, bool seekable = false, ReaderOptions options = {});
// Every message through the index (default filter); empty if there is no index.
std::vector<CapturedMessage> read_indexed(std::span<const std::byte> file, const ReadFilter& filter = {});

// A generated mission: side-scan pings on two channels, navigation at a higher rate, a depth channel,
// with log times slightly out of order between topics (as real recorders produce them).
struct MissionSpec {
  int pings = 40;              // side-scan pings per channel
  int samples_per_ping = 256;  // 16-bit samples
  int nav_per_ping = 3;        // nav messages per ping period
  bool attachment = true;      // an attachment and a metadata record mid-file
  uint32_t seed = 1;
};
struct Mission {
  std::vector<std::byte> file;
  std::vector<CapturedMessage> messages;  // in write order
  Statistics statistics;                  // as the writer reported it
};
Mission write_mission(const MissionSpec& spec, const WriterOptions& options);

// The top-level records of a file, found by walking opcode/length pairs from byte 8.
struct TopRecord {
  uint8_t opcode = 0;
  uint64_t offset = 0;
  uint64_t length = 0;  // whole record, prefix included
};
std::vector<TopRecord> walk_top_level(std::span<const std::byte> file);

// Conformance dump of one record: {"type": ..., "fields": [[name, value], ...]} sorted by name, integers
// as decimal strings, byte arrays as lists of decimal strings, maps as objects.
nlohmann::json dump_record(const Record& record);

}  // namespace auvkit::log::testing
