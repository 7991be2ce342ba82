// What every tool that reads or writes .auv shares: the writer options, inputs that digest what they
// read, and an output that carries its inputs' metadata, records this run's provenance and appears under
// its final name only when complete.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/cli.h"
#include "core/io.h"
#include "core/sha256.h"
#include "core/summary.h"
#include "log/mcap.h"
#include "msg/metadata.h"

namespace auvkit::tools {

// --compression none|lz4|zstd, --chunk-size BYTES, --zstd-level N: on every tool that writes .auv.
void add_writer_options(core::OptionTable& table);
log::WriterOptions writer_options(const core::OptionValues& values);

// An input file or standard input, hashed as it is read sequentially.
class LogInput {
 public:
  explicit LogInput(const std::string& path);
  const std::string& path() const { return path_; }
  core::DigestingSource& source() { return *source_; }
  bool seekable() const { return source_->seekable(); }
  // Bytes read so far; SHA-256 of them (call once, after the last read).
  msg::InputDigest digest();

 private:
  std::string path_;
  std::unique_ptr<core::DigestingSource> source_;
};

// The .auv a tool writes. Metadata records of the inputs pass through (mission and mountings once,
// earlier tools' provenance renumbered in order); this run's provenance is written at finish().
class LogOutput {
 public:
  // Opens -o (atomic file) or standard output (refused on a terminal).
  LogOutput(const core::Invocation& inv, const log::WriterOptions& options);
  // Writes to `path` instead of the invocation's -o (split writes several outputs).
  LogOutput(const core::Invocation& inv, const std::string& path, const log::WriterOptions& options);
  ~LogOutput();

  log::McapWriter& writer() { return *writer_; }
  core::ByteSink& sink() { return *sink_; }

  // Copies a message read from an input, mapping its channel and schema into this file.
  void write(const log::MessageView& message);
  // Passes an input's metadata record through (deduplicated; provenance renumbered).
  void pass_metadata(const log::Metadata& record);
  void pass_attachment(std::string_view name, std::string_view media_type, uint64_t log_time,
                       uint64_t create_time, std::span<const std::byte> data);

  void add_input(const msg::InputDigest& digest) { inputs_.push_back(digest); }
  // Writes this run's provenance (with `summary`'s figures), closes the file and renames it into place.
  void finish(const core::RunSummary& summary);
  uint64_t messages_written() const { return messages_; }

 private:
  const core::Invocation& inv_;
  std::unique_ptr<core::ByteSink> sink_;
  std::unique_ptr<log::McapWriter> writer_;
  std::unordered_map<const log::Channel*, uint16_t> channel_map_;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> passed_;
  std::vector<msg::InputDigest> inputs_;
  size_t provenance_count_ = 0;
  uint64_t messages_ = 0;
};

// Compiles a list of topic regular expressions (ECMAScript, matched anywhere unless anchored);
// an empty list matches every topic. Throws UsageError naming a bad pattern.
class TopicFilter {
 public:
  explicit TopicFilter(const std::vector<std::string>& patterns);
  bool matches(const std::string& topic) const;
  bool empty() const { return patterns_.empty(); }

 private:
  struct Compiled;
  std::vector<std::shared_ptr<Compiled>> patterns_;
  mutable std::unordered_map<std::string, bool> cache_;
};

}  // namespace auvkit::tools
