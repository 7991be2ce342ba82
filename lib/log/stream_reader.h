// StreamReader: reads an MCAP file front to back with no index, from any ByteSource (pipes included).
//
// Every record comes out in file order; a Chunk is replaced by the records inside it (and, with
// ReaderOptions::emit_chunk_records, preceded by the Chunk itself). Memory is bounded by one chunk: the
// reader holds the raw record being parsed plus one decompressed chunk, never the file.
//
// Damage: after the magic the reader never throws on bad input. At the first truncated or corrupt
// record (unknown opcode, length past the end, chunk CRC mismatch, failed decompression, malformed field,
// message on an undefined channel, data-section or summary CRC mismatch, missing trailing magic) it stops,
// having returned every record before it, and damage() says where and what. A chunk is all or nothing:
// it is decompressed, CRC-checked and its framing validated before its first record is returned.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "core/io.h"
#include "log/records.h"

namespace auvkit::log {

struct ReaderOptions {
  // Check chunk, attachment, data-section and summary CRCs (those the file records as non-zero).
  bool validate_crcs = true;
  // Also return each Chunk record (before its inner records), e.g. for `auvlog info` sizes.
  bool emit_chunk_records = false;
  // Opcodes MCAP does not define are damage by default: auvkit writes none, and treating them as
  // damage is what makes a corrupted opcode byte detectable. Set for files with extension records.
  bool skip_unknown_records = false;
  // Largest record or uncompressed chunk accepted. Bounds the memory a corrupt length can claim.
  uint64_t max_record_bytes = uint64_t{1} << 30;
  // Bytes asked of the source per read.
  size_t read_block_bytes = size_t{1} << 20;
};

class StreamReader {
 public:
  // Reads the magic. Throws core::InputError naming the source when the input is empty or does not start
  // with the MCAP magic (not an MCAP file at all).
  explicit StreamReader(core::ByteSource& source, ReaderOptions options = {});
  ~StreamReader();
  StreamReader(const StreamReader&) = delete;
  StreamReader& operator=(const StreamReader&) = delete;

  // The next record, or nullopt at the end of the file or at damage (then damage() is set). Spans in the
  // record point into the reader and are valid until the next call.
  std::optional<Record> next_record();
  // Skips to the next Message; false at the end or at damage. Cheaper than next_record(): no variant.
  bool next_message(MessageView& message);

  // What the reader has seen so far. Pointers to map elements stay valid for the reader's life.
  const std::optional<Header>& header() const;
  const std::map<uint16_t, Schema>& schemas() const;
  const std::map<uint16_t, Channel>& channels() const;
  const std::vector<Metadata>& metadata() const;
  // The Statistics record of the summary section, once read.
  const std::optional<Statistics>& statistics() const;

  // Where the file stopped being readable; nullopt while all is well.
  const std::optional<Damage>& damage() const;
  // True once the footer and trailing magic were read with no damage.
  bool complete() const;
  // File offset of the last record returned (of its chunk, for records inside a chunk).
  uint64_t record_offset() const;
  bool record_in_chunk() const;
  // Offset just past the DataEnd record (the summary's start), 0 until it is read.
  uint64_t data_end_offset() const;
  // Bytes consumed from the source so far.
  uint64_t position() const;
  uint64_t chunks_read() const;
  // High-water mark of the reader's buffers (raw input plus decompressed chunk): the memory bound.
  size_t max_buffered_bytes() const;
  const ReaderOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvkit::log
