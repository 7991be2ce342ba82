#include "log/compression.h"

#include <lz4frame.h>
#include <zstd.h>

#include <stdexcept>

#include "log/crc32.h"

namespace auvkit::log {

struct ChunkCompressor::Impl {
  Compression compression;
  int zstd_level = 3;
  ZSTD_CCtx* zstd = nullptr;
  LZ4F_cctx* lz4 = nullptr;

  ~Impl() {
    if (zstd) ZSTD_freeCCtx(zstd);
    if (lz4) LZ4F_freeCompressionContext(lz4);
  }
};

ChunkCompressor::ChunkCompressor(Compression compression, int zstd_level) : impl_(std::make_unique<Impl>()) {
  impl_->compression = compression;
  impl_->zstd_level = zstd_level;
  if (compression == Compression::kZstd) {
    impl_->zstd = ZSTD_createCCtx();
    if (!impl_->zstd) throw std::runtime_error("zstd: cannot create a compression context");
    ZSTD_CCtx_setParameter(impl_->zstd, ZSTD_c_compressionLevel, zstd_level);
    // The chunk CRC already guards the content; the frame records its size so readers can cross-check.
    ZSTD_CCtx_setParameter(impl_->zstd, ZSTD_c_checksumFlag, 0);
    ZSTD_CCtx_setParameter(impl_->zstd, ZSTD_c_contentSizeFlag, 1);
  } else if (compression == Compression::kLz4) {
    if (LZ4F_isError(LZ4F_createCompressionContext(&impl_->lz4, LZ4F_VERSION))) {
      throw std::runtime_error("lz4: cannot create a compression context");
    }
  }
}

ChunkCompressor::~ChunkCompressor() = default;

void ChunkCompressor::compress(std::span<const std::byte> in, Buffer& out) {
  if (impl_->compression == Compression::kZstd) {
    out.resize(ZSTD_compressBound(in.size()));
    size_t n = ZSTD_compress2(impl_->zstd, out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return;
  }
  if (impl_->compression != Compression::kLz4) throw std::logic_error("ChunkCompressor: no compression");
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.blockSizeID = LZ4F_max4MB;
  prefs.frameInfo.blockMode = LZ4F_blockLinked;
  prefs.frameInfo.contentSize = in.size();
  prefs.compressionLevel = 0;  // the fast default; lz4 is chosen for speed
  out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
  auto* dst = reinterpret_cast<char*>(out.data());
  size_t used = LZ4F_compressBegin(impl_->lz4, dst, out.size(), &prefs);
  if (LZ4F_isError(used)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(used));
  size_t n = LZ4F_compressUpdate(impl_->lz4, dst + used, out.size() - used, in.data(), in.size(), nullptr);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
  used += n;
  n = LZ4F_compressEnd(impl_->lz4, dst + used, out.size() - used, nullptr);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
  out.resize(used + n);
}

struct ChunkDecompressor::Impl {
  ZSTD_DCtx* zstd = nullptr;
  LZ4F_dctx* lz4 = nullptr;

  ~Impl() {
    if (zstd) ZSTD_freeDCtx(zstd);
    if (lz4) LZ4F_freeDecompressionContext(lz4);
  }

  std::string zstd_decompress(std::span<const std::byte> in, std::span<std::byte> out) {
    if (!zstd && !(zstd = ZSTD_createDCtx())) return "zstd: cannot create a decompression context";
    size_t n = ZSTD_decompressDCtx(zstd, out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) return std::string("zstd: ") + ZSTD_getErrorName(n);
    if (n != out.size()) {
      return "zstd: decompressed to " + std::to_string(n) + " bytes, the chunk declares " +
             std::to_string(out.size());
    }
    return {};
  }

  // The LZ4 frame API is incremental: feed input until the frame ends, checking that it neither stalls
  // (truncated input) nor produces more than the chunk's declared size. Several concatenated frames are
  // accepted, as the frame format allows.
  std::string lz4_decompress(std::span<const std::byte> in, std::span<std::byte> out) {
    if (!lz4 && LZ4F_isError(LZ4F_createDecompressionContext(&lz4, LZ4F_VERSION))) {
      return "lz4: cannot create a decompression context";
    }
    LZ4F_resetDecompressionContext(lz4);  // a previous corrupt chunk may have left it mid-frame
    size_t in_pos = 0;
    size_t out_pos = 0;
    bool frame_done = in.empty();
    while (in_pos < in.size()) {
      size_t src = in.size() - in_pos;
      size_t dst = out.size() - out_pos;
      size_t hint = LZ4F_decompress(lz4, out.data() + out_pos, &dst, in.data() + in_pos, &src, nullptr);
      if (LZ4F_isError(hint)) {
        LZ4F_resetDecompressionContext(lz4);
        return std::string("lz4: ") + LZ4F_getErrorName(hint);
      }
      in_pos += src;
      out_pos += dst;
      frame_done = hint == 0;
      if (!frame_done && src == 0 && dst == 0) {
        LZ4F_resetDecompressionContext(lz4);
        return "lz4: frame decompresses to more than the chunk's declared " + std::to_string(out.size()) +
               " bytes";
      }
    }
    if (!frame_done) {
      LZ4F_resetDecompressionContext(lz4);
      return "lz4: frame is truncated";
    }
    if (out_pos != out.size()) {
      return "lz4: decompressed to " + std::to_string(out_pos) + " bytes, the chunk declares " +
             std::to_string(out.size());
    }
    return {};
  }
};

ChunkDecompressor::ChunkDecompressor() : impl_(std::make_unique<Impl>()) {}
ChunkDecompressor::~ChunkDecompressor() = default;

std::string ChunkDecompressor::decompress(std::string_view compression, std::span<const std::byte> in,
                                          std::span<std::byte> out) {
  if (compression == "zstd") return impl_->zstd_decompress(in, out);
  if (compression == "lz4") return impl_->lz4_decompress(in, out);
  return "unsupported chunk compression '" + std::string(compression) + "'";
}

std::string decode_chunk(const Chunk& chunk, ChunkDecompressor& decompressor, Buffer& scratch,
                         bool validate_crc, uint64_t max_bytes, std::span<const std::byte>* records,
                         std::optional<uint32_t>* records_crc) {
  if (records_crc) records_crc->reset();
  if (chunk.uncompressed_size > max_bytes) {
    return "chunk declares " + std::to_string(chunk.uncompressed_size) +
           " uncompressed bytes, more than the reader's limit of " + std::to_string(max_bytes);
  }
  if (chunk.compression.empty()) {
    if (chunk.records.size() != chunk.uncompressed_size) {
      return "uncompressed chunk holds " + std::to_string(chunk.records.size()) + " bytes but declares " +
             std::to_string(chunk.uncompressed_size);
    }
    *records = chunk.records;
  } else {
    // Cheap plausibility checks before allocating what a corrupt size field claims.
    if (chunk.compression == "zstd") {
      unsigned long long frame_size = ZSTD_getFrameContentSize(chunk.records.data(), chunk.records.size());
      if (frame_size == ZSTD_CONTENTSIZE_ERROR) return "zstd: not a zstd frame";
      if (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size > chunk.uncompressed_size) {
        return "zstd: frame holds " + std::to_string(frame_size) + " bytes, the chunk declares " +
               std::to_string(chunk.uncompressed_size);
      }
    } else if (chunk.compression == "lz4" && chunk.uncompressed_size / 256 > chunk.records.size() + 1024) {
      // LZ4 cannot expand by more than about 255:1.
      return "lz4: chunk declares " + std::to_string(chunk.uncompressed_size) + " bytes from only " +
             std::to_string(chunk.records.size()) + " compressed";
    }
    scratch.resize(static_cast<size_t>(chunk.uncompressed_size));
    std::string error =
        decompressor.decompress(chunk.compression, chunk.records, {scratch.data(), scratch.size()});
    if (!error.empty()) return error;
    *records = scratch.span();
  }
  if (validate_crc && chunk.uncompressed_crc != 0) {
    uint32_t crc = crc32(*records);
    if (crc != chunk.uncompressed_crc) {
      return "chunk CRC mismatch (records hash to " + std::to_string(crc) + ", the chunk says " +
             std::to_string(chunk.uncompressed_crc) + ")";
    }
    if (records_crc) *records_crc = crc;
  }
  return {};
}

}  // namespace auvkit::log
