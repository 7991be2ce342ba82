#include "log/crc32.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace auvkit::log {
namespace {

std::vector<std::byte> random_bytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::byte> v(n);
  for (auto& b : v) b = static_cast<std::byte>(rng());
  return v;
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const char* check = "123456789";
  EXPECT_EQ(crc32_update(0, check, 9), 0xCBF43926u);
  EXPECT_EQ(crc32_update(0, "", 0), 0u);
}

TEST(Crc32, IncrementalEqualsOneShotAtEveryAlignment) {
  auto data = random_bytes(1000, 7);
  uint32_t whole = crc32(data);
  for (size_t split = 0; split <= 100; ++split) {
    uint32_t c = crc32_update(0, data.data(), split);
    c = crc32_update(c, data.data() + split, data.size() - split);
    ASSERT_EQ(c, whole) << split;
  }
}

uint32_t bitwise_reference(const std::byte* p, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= static_cast<uint8_t>(p[i]);
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

// Covers the table path, the carry-less-multiply path (256 bytes and up, where the CPU has it), their
// hand-over at every tail length, and unaligned starts.
TEST(Crc32, EveryKernelMatchesABitwiseReferenceAtEverySizeAndAlignment) {
  auto data = random_bytes(70000, 3);
  for (std::string_view kernel : detail::crc32_kernels()) {
    for (size_t offset = 0; offset < 16; ++offset) {
      for (size_t n = 0; n < 700; ++n) {
        ASSERT_EQ(detail::crc32_update_using(kernel, 0, data.data() + offset, n),
                  bitwise_reference(data.data() + offset, n))
            << kernel << " offset " << offset << " size " << n;
      }
    }
    for (size_t n : {size_t{4096}, size_t{65535}, size_t{69984}}) {
      EXPECT_EQ(detail::crc32_update_using(kernel, 0, data.data() + 1, n),
                bitwise_reference(data.data() + 1, n))
          << kernel << " " << n;
    }
    // Continuing from a non-zero CRC.
    uint32_t first = detail::crc32_update_using(kernel, 0, data.data(), 300);
    EXPECT_EQ(detail::crc32_update_using(kernel, first, data.data() + 300, 5000),
              bitwise_reference(data.data(), 5300))
        << kernel;
  }
  // The default picks one of them.
  EXPECT_EQ(crc32_update(0, data.data() + 3, 10000), bitwise_reference(data.data() + 3, 10000));
}

TEST(Crc32, CombineEqualsCrcOfConcatenation) {
  for (size_t len_b : {size_t{0}, size_t{1}, size_t{15}, size_t{16}, size_t{1000}, size_t{65537}}) {
    auto a = random_bytes(333, 1);
    auto b = random_bytes(len_b, 2);
    std::vector<std::byte> ab(a);
    ab.insert(ab.end(), b.begin(), b.end());
    EXPECT_EQ(crc32_combine(crc32(a), crc32(b), b.size()), crc32(ab)) << len_b;
  }
}

}  // namespace
}  // namespace auvkit::log
