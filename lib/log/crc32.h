// CRC-32 as MCAP uses it: the IEEE 802.3 / zlib polynomial (reflected 0xEDB88320), initial value and
// final XOR 0xFFFFFFFF. crc32("123456789") == 0xCBF43926.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace auvkit::log {

// Continues a CRC: crc32_update(crc32_update(0, a), b) == crc32 of a followed by b. Start from 0.
uint32_t crc32_update(uint32_t crc, const void* data, size_t size);
inline uint32_t crc32_update(uint32_t crc, std::span<const std::byte> bytes) {
  return crc32_update(crc, bytes.data(), bytes.size());
}
inline uint32_t crc32(std::span<const std::byte> bytes) { return crc32_update(0, bytes); }

// CRC of A followed by B from crc(A), crc(B) and |B|, without touching the bytes (O(log |B|)). Lets a
// reader fold an uncompressed chunk's CRC, which it checks anyway, into the data-section CRC instead of
// running a second pass over the same megabytes.
uint32_t crc32_combine(uint32_t crc_a, uint32_t crc_b, uint64_t size_b);

namespace detail {
// The implementations this CPU can run, slowest first ("tables", then "clmul" and "vpclmul" on x86-64
// with PCLMULQDQ / VPCLMULQDQ+AVX-512), and one of them by name: crc32_update() picks the fastest, and
// tests check every available one against a bitwise reference.
std::vector<std::string_view> crc32_kernels();
uint32_t crc32_update_using(std::string_view kernel, uint32_t crc, const void* data, size_t size);
}  // namespace detail

}  // namespace auvkit::log
