#include "log/compression.h"

#include <gtest/gtest.h>
#include <lz4frame.h>

#include <random>

#include "core/error.h"

namespace auvkit::log {
namespace {

std::vector<std::byte> compressible(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::byte> v(n);
  // Runs of slowly varying values with sparse noise: compressible by both codecs.
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<std::byte>((i / 7) % 13 + (rng() % 16 == 0 ? 1 : 0));
  return v;
}

TEST(CompressionName, RoundTripsAndRejectsUnknownNames) {
  EXPECT_EQ(compression_name(Compression::kNone), "");
  EXPECT_EQ(compression_name(Compression::kLz4), "lz4");
  EXPECT_EQ(compression_name(Compression::kZstd), "zstd");
  EXPECT_EQ(parse_compression("none"), Compression::kNone);
  EXPECT_EQ(parse_compression(""), Compression::kNone);
  EXPECT_EQ(parse_compression("lz4"), Compression::kLz4);
  EXPECT_EQ(parse_compression("zstd"), Compression::kZstd);
  EXPECT_THROW(parse_compression("gzip"), core::UsageError);
}

class CodecRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(CodecRoundTrip, DecompressesToTheOriginalAndRejectsDamage) {
  ChunkCompressor compressor(GetParam(), 3);
  ChunkDecompressor decompressor;
  const std::string name(compression_name(GetParam()));
  for (size_t n : {size_t{0}, size_t{1}, size_t{1000}, size_t{5 << 20}}) {
    auto input = compressible(n, static_cast<uint32_t>(n));
    Buffer packed;
    compressor.compress(input, packed);
    if (n > 1000) {
      EXPECT_LT(packed.size(), n / 2);
    }
    std::vector<std::byte> out(n);
    ASSERT_EQ(decompressor.decompress(name, packed.span(), out), "") << n;
    EXPECT_EQ(out, input);
    if (n == 0) continue;
    // Declared size too small or too large, truncated stream: all reported, none throw.
    std::vector<std::byte> small(n - 1), large(n + 1);
    EXPECT_NE(decompressor.decompress(name, packed.span(), small), "");
    EXPECT_NE(decompressor.decompress(name, packed.span(), large), "");
    EXPECT_NE(decompressor.decompress(name, packed.span().first(packed.size() / 2), out), "");
    // The context recovers after a failure.
    ASSERT_EQ(decompressor.decompress(name, packed.span(), out), "");
    EXPECT_EQ(out, input);
  }
}

INSTANTIATE_TEST_SUITE_P(Both, CodecRoundTrip, ::testing::Values(Compression::kLz4, Compression::kZstd));

TEST(Lz4Frame, DecodesFramesWrittenWithAnyFrameOptions) {
  // Other writers may choose other frame options: independent blocks, 64 KiB blocks, block and content
  // checksums, no content size. All are the LZ4 frame format and must decode.
  auto input = compressible(300000, 9);
  ChunkDecompressor decompressor;
  for (int variant = 0; variant < 4; ++variant) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.blockSizeID = variant % 2 ? LZ4F_max64KB : LZ4F_max1MB;
    prefs.frameInfo.blockMode = variant % 2 ? LZ4F_blockIndependent : LZ4F_blockLinked;
    prefs.frameInfo.contentChecksumFlag = variant >= 2 ? LZ4F_contentChecksumEnabled : LZ4F_noContentChecksum;
    prefs.frameInfo.blockChecksumFlag = variant >= 2 ? LZ4F_blockChecksumEnabled : LZ4F_noBlockChecksum;
    prefs.frameInfo.contentSize = variant == 1 ? 0 : input.size();
    std::vector<std::byte> frame(LZ4F_compressFrameBound(input.size(), &prefs));
    size_t n = LZ4F_compressFrame(frame.data(), frame.size(), input.data(), input.size(), &prefs);
    ASSERT_FALSE(LZ4F_isError(n));
    frame.resize(n);
    std::vector<std::byte> out(input.size());
    ASSERT_EQ(decompressor.decompress("lz4", frame, out), "") << variant;
    EXPECT_EQ(out, input);
  }
}

TEST(ChunkDecompressor, ReportsUnknownCompression) {
  ChunkDecompressor decompressor;
  std::vector<std::byte> in(4), out(4);
  EXPECT_NE(decompressor.decompress("brotli", in, out).find("unsupported"), std::string::npos);
}

}  // namespace
}  // namespace auvkit::log
