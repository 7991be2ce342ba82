// McapWriter: writes an MCAP (.auv) file to any ByteSink, pipe or file, without ever seeking.
//
// Layout written:
//   magic, Header, { Schema | Channel | Chunk(Schema|Channel|Message...) MessageIndex... | Attachment |
//   Metadata }..., DataEnd(data-section CRC), summary [Schema... Channel... Statistics ChunkIndex...
//   AttachmentIndex... MetadataIndex...], SummaryOffset per group, Footer(summary CRC), magic.
//
// Because every offset the summary needs is a count of bytes already written, the summary and all
// indexes are written at the end even to a pipe. Memory is bounded by one chunk (uncompressed plus its
// compressed copy) plus the indexes (about 100 bytes per chunk, attachment and metadata record).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/io.h"
#include "log/records.h"

namespace auvkit::log {

struct WriterOptions {
  Compression compression = Compression::kZstd;
  // A chunk is closed once its uncompressed records reach this size. 4 MiB keeps compression ratios
  // near their asymptote while bounding reader memory and the data lost to a torn write.
  uint64_t chunk_size = 4 << 20;
  // zstd level 3 (zstd's own default) compresses 16-bit sonar samples at well over 100 MB/s on one
  // core, i.e. thousands of times the 164 kB/s of a 2 x 4096-sample, 10 Hz side-scan; higher levels
  // cost 2-10x the time for a few percent.
  int zstd_level = 3;
  std::string profile = "protobuf";
  std::string library = "auvkit";
  bool use_chunks = true;       // false: messages go straight into the data section, unindexed
  bool message_indexes = true;  // MessageIndex records after each chunk
  bool summary = true;          // summary section, summary offsets, footer pointers
};

class McapWriter {
 public:
  // Writes the magic and the Header at once. The sink must outlive the writer.
  explicit McapWriter(core::ByteSink& sink, WriterOptions options = {});
  // Closes if not closed yet; never throws (errors are lost: call close() to see them).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Returns the id (>= 1) of the schema; an identical schema added before returns its id again.
  uint16_t add_schema(std::string_view name, std::string_view encoding, std::span<const std::byte> data);
  // schema_id 0 means "no schema". Identical channels are deduplicated the same way. Throws
  // core::UsageError for an unknown schema id or when 65535 channels exist.
  uint16_t add_channel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  // `sequence` defaults to one more than the channel's previous message (starting at 0).
  // Throws core::UsageError for an unknown channel, core::OutputError/BrokenPipe from the sink.
  void write_message(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
                     std::span<const std::byte> data, std::optional<uint32_t> sequence = std::nullopt);
  // Attachments and metadata sit outside chunks: the open chunk is written first, so that a streamed
  // reader sees records in the order they were written.
  void write_attachment(std::string_view name, std::string_view media_type, uint64_t log_time_ns,
                        uint64_t create_time_ns, std::span<const std::byte> data);
  void write_metadata(std::string_view name, const std::map<std::string, std::string>& entries);

  // Writes the last chunk, DataEnd, summary, summary offsets, footer and magic, then flushes the sink
  // (commit() stays the caller's decision). Idempotent; nothing may be written afterwards.
  void close();
  bool closed() const;

  const Statistics& statistics() const;
  // Bytes written so far (the file offset of the next record).
  uint64_t bytes_written() const;
  const WriterOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvkit::log
