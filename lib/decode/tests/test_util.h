// Running a decoder over bytes in memory, for the decoder tests.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/io.h"
#include "core/summary.h"
#include "decode/decoder.h"

namespace auvkit::decode::test {

// What one decode produced.
struct Decoded {
  CollectingSink sink;
  DecodeStats stats;
  core::RunSummary summary{"test"};
  std::vector<std::string> warnings;
  std::vector<msg::SensorMounting> sensors;

  size_t count(std::string_view topic) const { return sink.count(topic); }
  const std::deque<HeldMessage>& messages() const { return sink.messages(); }
};

struct DecodeOptions {
  std::vector<std::string> sets;  // "key=value", as --set
  bool seekable = false;          // false: the source behaves like a pipe
  size_t max_read = 0;            // > 0: every read() returns at most this many bytes (random 1..max_read)
};

// Runs decoder `id` (from the registry) over `bytes` to the end.
std::unique_ptr<Decoded> decode(std::string_view id, std::span<const std::byte> bytes,
                                const DecodeOptions& options = {});
std::unique_ptr<Decoded> decode(std::string_view id, std::string_view text,
                                const DecodeOptions& options = {});

std::vector<std::byte> bytes(std::string_view text);
std::string text(std::span<const std::byte> bytes);
std::vector<std::byte> file_bytes(const std::filesystem::path& path);

// True when both hold the same messages (topic, log time, serialized bytes), in order.
bool same_messages(const std::deque<HeldMessage>& a, const std::deque<HeldMessage>& b,
                   std::string* why = nullptr);
bool same_message(const HeldMessage& a, const HeldMessage& b);

// A source that returns short reads of random length (1..max), to exercise buffer boundaries.
class ShortReadSource final : public core::ByteSource {
 public:
  ShortReadSource(std::span<const std::byte> bytes, size_t max_read, unsigned seed = 7);
  size_t read(void* data, size_t size) override;
  uint64_t position() const override { return pos_; }
  std::string name() const override { return "<short reads>"; }

 private:
  std::span<const std::byte> bytes_;
  size_t max_;
  unsigned state_;
  uint64_t pos_ = 0;
};

}  // namespace auvkit::decode::test
