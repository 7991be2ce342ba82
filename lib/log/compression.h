// Chunk compression (internal to lib/log): zstd and the LZ4 *frame* format, which is what MCAP's "lz4"
// means (not raw LZ4 blocks). Contexts are created once and reused for every chunk, because creating a
// zstd context costs more than compressing a small chunk.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "log/buffer.h"
#include "log/records.h"

namespace auvkit::log {

class ChunkCompressor {
 public:
  ChunkCompressor(Compression compression, int zstd_level);
  ~ChunkCompressor();
  ChunkCompressor(const ChunkCompressor&) = delete;
  ChunkCompressor& operator=(const ChunkCompressor&) = delete;

  // Replaces `out` with the compressed form of `in` (one zstd frame or one LZ4 frame holding the content
  // size). Must not be called for Compression::kNone. Throws std::runtime_error if the library fails.
  void compress(std::span<const std::byte> in, Buffer& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ChunkDecompressor {
 public:
  ChunkDecompressor();
  ~ChunkDecompressor();
  ChunkDecompressor(const ChunkDecompressor&) = delete;
  ChunkDecompressor& operator=(const ChunkDecompressor&) = delete;

  // Decompresses `in` (compression "zstd" or "lz4") into exactly `out.size()` bytes. Returns an empty
  // string on success, else what was wrong (unknown compression, corrupt stream, size mismatch); never
  // throws on bad input.
  std::string decompress(std::string_view compression, std::span<const std::byte> in,
                         std::span<std::byte> out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A chunk's records, uncompressed and checked: the span points into the chunk itself (compression "")
// or into `scratch`. Returns an empty string on success, else what is wrong with the chunk (size beyond
// `max_bytes`, size mismatch, decompression failure, CRC mismatch). `records_crc` receives the CRC of the
// uncompressed records when it was computed (validate_crc and a non-zero uncompressed_crc).
std::string decode_chunk(const Chunk& chunk, ChunkDecompressor& decompressor, Buffer& scratch,
                         bool validate_crc, uint64_t max_bytes, std::span<const std::byte>* records,
                         std::optional<uint32_t>* records_crc = nullptr);

}  // namespace auvkit::log
