// Memory boundedness: both readers over long files generated lazily (never held in memory) keep their
// buffers at about one chunk, however long the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "log/compression.h"
#include "log/crc32.h"
#include "log/mcap.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {

// magic Header Channel { Chunk MessageIndex } x N DataEnd [summary] Footer magic, produced on demand.
// Chunk i holds messages at times i * kChunkSpan + j * kStep, so chunks are disjoint in time like a
// recording's; for a compressed file the chunks are identical copies (the streamed reader does not care).
class GeneratedMcap final : public core::ByteSource {
 public:
  static constexpr uint64_t kStep = 1000;

  GeneratedMcap(size_t chunks, size_t messages_per_chunk, size_t message_bytes, Compression compression,
                bool seekable)
      : chunks_(chunks), per_chunk_(messages_per_chunk), seekable_(seekable) {
    span_ = kStep * messages_per_chunk;
    prefix_.append(kMagic.data(), kMagic.size());
    wire::append_record(prefix_, Header{"protobuf", "generator"});
    Channel channel{1, 0, "/sonar/sss/port", "raw", {}};
    wire::append_record(prefix_, channel);

    // Chunk records: patched per chunk when uncompressed (times), copied verbatim when compressed.
    Buffer records;
    std::vector<size_t> message_times;  // offsets of log_time fields in `records`
    MessageIndex index{1, {}};
    std::vector<std::byte> payload(message_bytes);
    for (size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::byte>((i / 16) & 0x3F);
    for (size_t j = 0; j < messages_per_chunk; ++j) {
      index.records.emplace_back(j * kStep, records.size());
      message_times.push_back(records.size() + 9 + 6);
      wire::append_message(records, 1, static_cast<uint32_t>(j), j * kStep, j * kStep, payload);
    }
    uncompressed_size_ = records.size();
    Chunk chunk{0, (messages_per_chunk - 1) * kStep,           records.size(),
                0, std::string(compression_name(compression)), {}};
    Buffer compressed;
    std::span<const std::byte> body = records.span();
    if (compression != Compression::kNone) {
      ChunkCompressor compressor(compression, 1);
      compressor.compress(records.span(), compressed);
      body = compressed.span();
      chunk.uncompressed_crc = crc32(records.span());  // identical chunks: the CRC holds for all
    }
    wire::append_chunk_prefix(unit_, chunk, body.size());
    const size_t records_at = unit_.size();
    unit_.append(body);
    chunk_length_ = unit_.size();
    compressed_size_ = body.size();
    const size_t index_at = unit_.size();
    wire::append_record(unit_, index);
    if (compression == Compression::kNone) {
      patches_ = {9, 17};  // the chunk's start and end times
      for (size_t t : message_times) {
        patches_.push_back(records_at + t);      // log_time
        patches_.push_back(records_at + t + 8);  // publish_time
      }
      // MessageIndex entries: opcode, length, channel u16, array length u32, then (time, offset) pairs.
      for (size_t j = 0; j < messages_per_chunk; ++j) patches_.push_back(index_at + 9 + 2 + 4 + 16 * j);
    }

    wire::append_record(suffix_, DataEnd{0});
    Footer footer;
    if (seekable) {
      footer.summary_start = data_end_at() + suffix_.size();
      wire::append_record(suffix_, channel);
      for (size_t i = 0; i < chunks; ++i) {
        ChunkIndex ci;
        ci.message_start_time = time_offset(i);
        ci.message_end_time = time_offset(i) + chunk.message_end_time;
        ci.chunk_start_offset = prefix_.size() + i * unit_.size();
        ci.chunk_length = chunk_length_;
        ci.message_index_offsets = {{1, ci.chunk_start_offset + chunk_length_}};
        ci.message_index_length = unit_.size() - chunk_length_;
        ci.compression = chunk.compression;
        ci.compressed_size = compressed_size_;
        ci.uncompressed_size = uncompressed_size_;
        wire::append_record(suffix_, ci);
      }
    }
    wire::append_record(suffix_, footer);
    suffix_.append(kMagic.data(), kMagic.size());
    current_.resize(unit_.size());
  }

  uint64_t total_messages() const { return chunks_ * per_chunk_; }
  uint64_t uncompressed_chunk_bytes() const { return uncompressed_size_; }
  uint64_t chunk_record_bytes() const { return chunk_length_; }

  size_t read(void* data, size_t size) override {
    size_t n = copy_at(position_, static_cast<std::byte*>(data), size);
    position_ += n;
    return n;
  }
  uint64_t position() const override { return position_; }
  std::string name() const override { return "<generated>"; }
  bool seekable() const override { return seekable_; }
  uint64_t size() const override { return data_end_at() + suffix_.size(); }
  size_t read_at(uint64_t offset, void* data, size_t size) const override {
    return copy_at(offset, static_cast<std::byte*>(data), size);
  }
  void seek(uint64_t offset) override { position_ = offset; }

 private:
  uint64_t data_end_at() const { return prefix_.size() + chunks_ * unit_.size(); }
  uint64_t time_offset(size_t chunk) const { return patches_.empty() ? 0 : chunk * span_; }

  // Materialises chunk i in current_ (only one at a time: the generator's own memory stays small).
  void make_unit(size_t i) const {
    if (current_index_ == i) return;
    std::memcpy(current_.data(), unit_.data(), unit_.size());
    for (size_t at : patches_) {
      uint64_t v = wire::load_le<uint64_t>(unit_.data() + at) + i * span_;
      wire::store_le<uint64_t>(current_.data() + at, v);
    }
    current_index_ = i;
  }

  size_t copy_at(uint64_t offset, std::byte* dst, size_t size) const {
    size_t done = 0;
    while (done < size) {
      uint64_t at = offset + done;
      size_t n;
      if (at < prefix_.size()) {
        n = std::min<uint64_t>(size - done, prefix_.size() - at);
        std::memcpy(dst + done, prefix_.data() + at, n);
      } else if (at < data_end_at()) {
        size_t i = static_cast<size_t>((at - prefix_.size()) / unit_.size());
        size_t in_unit = static_cast<size_t>((at - prefix_.size()) % unit_.size());
        make_unit(i);
        n = std::min<uint64_t>(size - done, unit_.size() - in_unit);
        std::memcpy(dst + done, current_.data() + in_unit, n);
      } else if (at < size_of()) {
        n = std::min<uint64_t>(size - done, size_of() - at);
        std::memcpy(dst + done, suffix_.data() + (at - data_end_at()), n);
      } else {
        break;
      }
      done += n;
    }
    return done;
  }
  uint64_t size_of() const { return data_end_at() + suffix_.size(); }

  size_t chunks_, per_chunk_;
  bool seekable_;
  uint64_t span_ = 0;
  Buffer prefix_, unit_, suffix_;
  std::vector<size_t> patches_;
  uint64_t uncompressed_size_ = 0, chunk_length_ = 0, compressed_size_ = 0;
  mutable Buffer current_;
  mutable size_t current_index_ = SIZE_MAX;
  uint64_t position_ = 0;
};

TEST(Memory, StreamedReaderHoldsOneChunkOverAGigabyteFromAPipe) {
  // 1024 chunks x 256 messages x 4 KiB: 1 GiB of data section, never in memory at once.
  GeneratedMcap source(1024, 256, 4096, Compression::kNone, /*seekable=*/false);
  ASSERT_GT(source.size(), uint64_t{1} << 30);
  StreamReader reader(source);
  MessageView view;
  uint64_t count = 0, last_time = 0;
  bool ordered = true;
  while (reader.next_message(view)) {
    ordered &= view.log_time >= last_time;
    last_time = view.log_time;
    ++count;
  }
  ASSERT_FALSE(reader.damage()) << to_string(*reader.damage());
  EXPECT_TRUE(reader.complete());
  EXPECT_EQ(count, source.total_messages());
  EXPECT_TRUE(ordered);
  EXPECT_EQ(reader.chunks_read(), 1024u);
  // One chunk record plus slack; the file is over a thousand times that.
  EXPECT_LE(reader.max_buffered_bytes(), 2 * source.chunk_record_bytes());
  EXPECT_GE(reader.max_buffered_bytes(), source.chunk_record_bytes());
}

TEST(Memory, StreamedReaderHoldsOneCompressedAndOneDecompressedChunk) {
  GeneratedMcap source(200, 256, 4096, Compression::kZstd, /*seekable=*/false);
  StreamReader reader(source);
  MessageView view;
  uint64_t count = 0;
  while (reader.next_message(view)) ++count;
  ASSERT_FALSE(reader.damage()) << to_string(*reader.damage());
  EXPECT_EQ(count, source.total_messages());
  EXPECT_LE(reader.max_buffered_bytes(),
            source.chunk_record_bytes() + source.uncompressed_chunk_bytes() + (size_t{2} << 20));
}

TEST(Memory, IndexedReaderHoldsTheChunksOpenAtOnceNotTheFile) {
  GeneratedMcap source(256, 256, 4096, Compression::kNone, /*seekable=*/true);
  auto reader = IndexedReader::open(source);
  ASSERT_TRUE(reader->has_index()) << reader->index_problem();
  ASSERT_EQ(reader->chunk_indexes().size(), 256u);
  uint64_t count = 0, last = 0;
  bool ordered = true;
  reader->read_messages({}, [&](const MessageView& m) {
    ordered &= m.log_time >= last;
    last = m.log_time;
    ++count;
    return true;
  });
  EXPECT_EQ(count, source.total_messages());
  EXPECT_TRUE(ordered);
  EXPECT_EQ(reader->chunks_decompressed(), 256u);
  EXPECT_FALSE(reader->damage());
  // Chunks are disjoint in time: one open, one just finished, one recycled at most.
  EXPECT_LE(reader->max_buffered_bytes(), 4 * source.chunk_record_bytes());

  // A window inside chunk 100 decompresses only that chunk.
  ReadFilter window;
  window.start_ns = (uint64_t{100} * 256 + 10) * GeneratedMcap::kStep;
  window.end_ns = window.start_ns + 5 * GeneratedMcap::kStep;
  uint64_t before = reader->chunks_decompressed();
  std::vector<uint64_t> times;
  reader->read_messages(window, [&](const MessageView& m) {
    times.push_back(m.log_time);
    return true;
  });
  EXPECT_EQ(reader->chunks_decompressed() - before, 1u);
  ASSERT_EQ(times.size(), 5u);
  EXPECT_EQ(times.front(), window.start_ns);
}

}  // namespace
}  // namespace auvkit::log
