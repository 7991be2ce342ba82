// Messages of one .auv input that match a topic filter and a time window, read through the file's index
// when it has one (seek by time, skip chunks of other topics) and by streaming it otherwise (pipes,
// files without a summary, damaged files). Metadata and attachments are handed to callbacks.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "log/mcap.h"
#include "tools/log_io.h"

namespace auvkit::tools {

struct MessageFilter {
  std::vector<std::string> topics;  // regular expressions; empty = all
  std::string start;                // core::parse_time_ns text; empty = from the beginning
  std::string end;                  // exclusive; empty = to the end
};

class FilteredReader {
 public:
  struct Callbacks {
    std::function<void(const log::Metadata&)> metadata;
    std::function<void(std::string_view name, std::string_view media_type, uint64_t log_time, uint64_t create_time,
                       std::span<const std::byte> data)>
        attachment;
  };
  // use_index: read through the index when the input is a seekable file that has one.
  FilteredReader(LogInput& input, const MessageFilter& filter, bool use_index, Callbacks callbacks = {});
  ~FilteredReader();

  // The next matching message; false at the end or at damage.
  bool next(log::MessageView& message);
  // Where the input stopped being readable (streamed), or the first damaged chunk (indexed).
  std::optional<log::Damage> damage() const;
  uint64_t damaged_chunks() const;
  bool used_index() const { return indexed_ != nullptr; }
  // True when the whole input was read sequentially (so its digest covers the file).
  bool read_in_full() const;
  // The input's provenance entry: its SHA-256 when it was read in full; read through the index, not every
  // byte was hashed, so the digest is left empty and the size is the file's.
  msg::InputDigest input_digest();

 private:
  void resolve_window(uint64_t first_time);
  LogInput& input_;
  MessageFilter filter_;
  TopicFilter topics_;
  Callbacks callbacks_;
  std::unique_ptr<log::IndexedReader> indexed_;
  std::unique_ptr<log::MessageCursor> cursor_;
  std::unique_ptr<log::StreamReader> stream_;
  bool window_resolved_ = false;
  uint64_t start_ns_ = 0;
  uint64_t end_ns_ = UINT64_MAX;
};

}  // namespace auvkit::tools
