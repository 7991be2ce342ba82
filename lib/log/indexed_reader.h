// IndexedReader: random access to an MCAP file through its summary (seekable sources only).
//
// open() reads the footer, then the summary section (schemas, channels, statistics, chunk, attachment
// and metadata indexes), checking the summary CRC. Messages are then read by time range and topic,
// decompressing only the chunks whose time range and channel set can match, and returned in log-time
// order across overlapping chunks (ties in file order). Memory is bounded by the chunks open at once:
// one or two for a file written in time order.
//
// A file with no usable index (a pipe, no footer because it was cut, no summary, a bad summary CRC,
// messages outside chunks) opens with has_index() false and index_problem() saying why; read it with
// StreamReader instead.
#pragma once

#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/io.h"
#include "log/records.h"
#include "log/stream_reader.h"

namespace auvkit::log {

struct ReadFilter {
  std::vector<std::string> topics;  // empty: every topic
  // Half-open window [start_ns, end_ns) on log_time, so consecutive windows never share a message.
  // end_ns = max means "no upper bound" (a message at the maximum time is included).
  uint64_t start_ns = 0;
  uint64_t end_ns = std::numeric_limits<uint64_t>::max();

  bool unbounded_end() const { return end_ns == std::numeric_limits<uint64_t>::max(); }
  bool contains(uint64_t log_time) const { return log_time >= start_ns && (log_time < end_ns || unbounded_end()); }
  // Whether [first, last] (a chunk's message times) can hold a message in the window.
  bool overlaps(uint64_t first, uint64_t last) const {
    return last >= start_ns && (first < end_ns || unbounded_end());
  }
};

class IndexedReader;

// Pull-style iteration over the messages of one query (`auvlog merge` pulls from several files).
class MessageCursor {
 public:
  ~MessageCursor();
  MessageCursor(const MessageCursor&) = delete;
  MessageCursor& operator=(const MessageCursor&) = delete;
  // The next message in log-time order; false when done. The view is valid until the next call.
  bool next(MessageView& message);

 private:
  friend class IndexedReader;
  struct Impl;
  explicit MessageCursor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class IndexedReader {
 public:
  // Throws core::InputError when the source does not start with the MCAP magic. Everything else wrong
  // with the file shows in has_index()/index_problem(), never as an exception.
  static std::unique_ptr<IndexedReader> open(core::ByteSource& source, ReaderOptions options = {});
  ~IndexedReader();
  IndexedReader(const IndexedReader&) = delete;
  IndexedReader& operator=(const IndexedReader&) = delete;

  // A summary section was found and its CRC and records are sound.
  bool summary_present() const;
  // The messages can be reached through the summary: it is present, and there are chunk indexes (or
  // the statistics say there are no messages at all).
  bool has_index() const;
  // Why has_index() is false (empty when it is true).
  const std::string& index_problem() const;

  const std::optional<Header>& header() const;
  const Footer& footer() const;
  const std::optional<Statistics>& statistics() const;
  // Schemas and channels of the summary, plus those found inside chunks read so far.
  const std::map<uint16_t, Schema>& schemas() const;
  const std::map<uint16_t, Channel>& channels() const;
  const std::vector<ChunkIndex>& chunk_indexes() const;
  const std::vector<AttachmentIndex>& attachment_indexes() const;
  const std::vector<MetadataIndex>& metadata_indexes() const;
  const std::vector<SummaryOffset>& summary_offsets() const;

  // Messages matching `filter` in log-time order. The cursor must not outlive the reader; one cursor at
  // a time shares the reader's decompression buffers safely, several work but each holds its chunks.
  std::unique_ptr<MessageCursor> messages(const ReadFilter& filter = {});
  // Convenience over messages(): calls `on_message(const MessageView&)` for each. A callback returning
  // bool stops the query by returning false; one returning void sees every message. Returns the number
  // of messages delivered.
  template <typename OnMessage>
  uint64_t read_messages(const ReadFilter& filter, OnMessage&& on_message) {
    auto cursor = messages(filter);
    MessageView view;
    uint64_t count = 0;
    while (cursor->next(view)) {
      ++count;
      if constexpr (std::is_void_v<std::invoke_result_t<OnMessage&, const MessageView&>>) {
        on_message(view);
      } else if (!on_message(view)) {
        break;
      }
    }
    return count;
  }

  // The uncompressed, CRC-checked records of one chunk. Throws core::InputError naming the file and the
  // chunk's offset when the chunk is damaged.
  std::vector<std::byte> read_chunk_records(const ChunkIndex& index);
  // The MessageIndex records after a chunk. Throws core::InputError when they are damaged.
  std::vector<MessageIndex> read_message_indexes(const ChunkIndex& index);
  // Throws core::InputError when the record is damaged (CRC mismatch included).
  struct OwnedAttachment {
    uint64_t log_time = 0;
    uint64_t create_time = 0;
    std::string name;
    std::string media_type;
    std::vector<std::byte> data;
  };
  OwnedAttachment read_attachment(const AttachmentIndex& index);
  Metadata read_metadata(const MetadataIndex& index);

  // Chunks read and decompressed by message queries so far (to check that queries touch only the chunks
  // they need).
  uint64_t chunks_decompressed() const;
  // High-water mark of the chunk buffers held by message queries (the memory bound: the chunks open at
  // once, plus a few recycled buffers).
  size_t max_buffered_bytes() const;
  // Chunks skipped while reading messages because they were damaged, and the first such damage.
  uint64_t damaged_chunks() const;
  const std::optional<Damage>& damage() const;

 private:
  friend class MessageCursor;
  struct Impl;
  IndexedReader();
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvkit::log
