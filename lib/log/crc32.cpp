#include "log/crc32.h"

#include <array>
#include <bit>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define AUVKIT_CRC32_CLMUL 1
#endif

namespace auvkit::log {
namespace {

constexpr uint32_t kPolynomial = 0xEDB88320u;  // x^32 + x^26 + ... + 1, bit-reversed

// Slicing-by-16 tables: kTables[0] is the classic byte table; kTables[k][b] is the CRC contribution of
// byte b followed by k zero bytes, so 16 input bytes fold into the CRC with 16 independent look-ups per
// step instead of a 16-long dependency chain. About 4 GB/s on a current x86 core, well above the read
// rates the readers aim for.
using Tables = std::array<std::array<uint32_t, 256>, 16>;

constexpr Tables make_tables() {
  Tables t{};
  for (uint32_t b = 0; b < 256; ++b) {
    uint32_t c = b;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (c >> 1) ^ kPolynomial : c >> 1;
    t[0][b] = c;
  }
  for (size_t k = 1; k < 16; ++k) {
    for (uint32_t b = 0; b < 256; ++b) t[k][b] = (t[k - 1][b] >> 8) ^ t[0][t[k - 1][b] & 0xFFu];
  }
  return t;
}

constexpr Tables kTables = make_tables();

inline uint32_t load_le32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
  return v;
}

// Polynomial product a*b modulo the CRC polynomial, in the reflected representation (bit 31 is x^0).
uint32_t multiply_mod_p(uint32_t a, uint32_t b) {
  uint32_t product = 0;
  for (uint32_t m = 1u << 31; m != 0; m >>= 1) {
    if (a & m) product ^= b;
    b = (b & 1u) ? (b >> 1) ^ kPolynomial : b >> 1;  // b *= x
  }
  return product;
}

// kPowers[k] = x^(2^k) mod P, so x^n is a product over the set bits of n.
std::array<uint32_t, 67> make_powers() {
  std::array<uint32_t, 67> p{};
  p[0] = 1u << 30;  // x^1
  for (size_t k = 1; k < p.size(); ++k) p[k] = multiply_mod_p(p[k - 1], p[k - 1]);
  return p;
}

// x^n mod P (reflected, bit 31 = x^0).
uint32_t x_pow_mod_p(uint64_t n);

// The CRC register (pre-inverted form) advanced over `size` bytes with the slicing tables.
uint32_t crc32_tables(uint32_t c, const unsigned char* p, size_t size) {
  const auto& t = kTables;
  while (size >= 16) {
    uint32_t a = load_le32(p) ^ c;
    uint32_t b = load_le32(p + 4);
    uint32_t d = load_le32(p + 8);
    uint32_t e = load_le32(p + 12);
    c = t[15][a & 0xFF] ^ t[14][(a >> 8) & 0xFF] ^ t[13][(a >> 16) & 0xFF] ^ t[12][a >> 24] ^
        t[11][b & 0xFF] ^ t[10][(b >> 8) & 0xFF] ^ t[9][(b >> 16) & 0xFF] ^ t[8][b >> 24] ^ t[7][d & 0xFF] ^
        t[6][(d >> 8) & 0xFF] ^ t[5][(d >> 16) & 0xFF] ^ t[4][d >> 24] ^ t[3][e & 0xFF] ^
        t[2][(e >> 8) & 0xFF] ^ t[1][(e >> 16) & 0xFF] ^ t[0][e >> 24];
    p += 16;
    size -= 16;
  }
  while (size-- > 0) c = (c >> 8) ^ t[0][(c ^ *p++) & 0xFF];
  return c;
}

#ifdef AUVKIT_CRC32_CLMUL
// Carry-less multiplication folding (the method of Intel's "Fast CRC Computation for Generic
// Polynomials Using PCLMULQDQ"), about 5x the table speed: this is what keeps CRC validation from
// dominating an uncompressed streamed read.
//
// A 128-bit register holds 16 message bytes; bit i (LSB of the first byte = bit 0) is the coefficient
// of x^(127-i). Split it into H (low qword, the higher-degree half) and L (high qword). Moving it D bits
// further into the message multiplies it by x^D:
//     X x^D = H x^(D+64) + L x^D  ==  H (x^(D+64) mod P) + L (x^D mod P)   (mod P),
// each product at most 95 bits wide. A carry-less product of two such 64-bit lanes comes out with bit m
// meaning x^(126-m), one degree short of the register convention, so the constants are x^(D+63) and
// x^(D-1) mod P, put in a lane with degree d at bit 63-d. The last 128-bit remainder is then congruent
// to the whole message processed so far, and the table code finishes it.
struct FoldConstants {
  __m128i by4;  // D = 512: four accumulators 64 bytes apart
  __m128i by1;  // D = 128
};

// x^n mod P in a 64-bit lane, degree d at bit 63-d.
long long fold_lane(uint64_t n) {
  const uint64_t v = uint64_t{x_pow_mod_p(n)} << 32;
  return static_cast<long long>(v);
}

__m128i fold_constant_pair(uint64_t distance_bits) {
  return _mm_set_epi64x(fold_lane(distance_bits - 1), fold_lane(distance_bits + 63));
}

const FoldConstants& fold_constants() {
  static const FoldConstants k{fold_constant_pair(512), fold_constant_pair(128)};
  return k;
}

__attribute__((target("pclmul,sse2"))) inline __m128i fold(__m128i x, __m128i k, __m128i next) {
  __m128i high = _mm_clmulepi64_si128(x, k, 0x00);  // H * (x^(D+63) mod P)
  __m128i low = _mm_clmulepi64_si128(x, k, 0x11);   // L * (x^(D-1) mod P)
  return _mm_xor_si128(_mm_xor_si128(high, low), next);
}

__attribute__((target("pclmul,sse2"))) uint32_t crc32_clmul(uint32_t c, const unsigned char* p, size_t size) {
  const FoldConstants& k = fold_constants();
  auto load = [](const unsigned char* q) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(q)); };
  // The register's pre-inverted value enters as an XOR onto the first four message bytes.
  __m128i x0 = _mm_xor_si128(load(p), _mm_cvtsi32_si128(static_cast<int>(c)));
  __m128i x1 = load(p + 16), x2 = load(p + 32), x3 = load(p + 48);
  p += 64;
  size -= 64;
  while (size >= 64) {
    x0 = fold(x0, k.by4, load(p));
    x1 = fold(x1, k.by4, load(p + 16));
    x2 = fold(x2, k.by4, load(p + 32));
    x3 = fold(x3, k.by4, load(p + 48));
    p += 64;
    size -= 64;
  }
  __m128i x = fold(fold(fold(x0, k.by1, x1), k.by1, x2), k.by1, x3);
  while (size >= 16) {
    x = fold(x, k.by1, load(p));
    p += 16;
    size -= 16;
  }
  alignas(16) unsigned char rest[16];
  _mm_store_si128(reinterpret_cast<__m128i*>(rest), x);
  return crc32_tables(crc32_tables(0, rest, 16), p, size);
}

// The same folding on 512-bit registers (VPCLMULQDQ, AVX-512): each register holds four consecutive
// 16-byte blocks, every 128-bit lane folds exactly like the SSE code, and four registers 256 bytes
// apart fold by D = 2048. About 3x the SSE path where the CPU has it (AMD Zen 4/5, Intel Ice Lake on).
__attribute__((target("avx512f,vpclmulqdq"))) inline __m512i fold512(__m512i x, __m512i k, __m512i next) {
  __m512i high = _mm512_clmulepi64_epi128(x, k, 0x00);
  __m512i low = _mm512_clmulepi64_epi128(x, k, 0x11);
  return _mm512_xor_si512(_mm512_xor_si512(high, low), next);
}

__attribute__((target("avx512f"))) inline __m512i load512(const unsigned char* p) {
  return _mm512_loadu_si512(p);
}

__attribute__((target("avx512f,vpclmulqdq,pclmul"))) uint32_t crc32_vpclmul(uint32_t c,
                                                                            const unsigned char* p,
                                                                            size_t size) {
  // Per 128-bit lane: low qword for the H half (x^(D+63)), high qword for the L half (x^(D-1)).
  static const long long h2048 = fold_lane(2048 + 63), l2048 = fold_lane(2048 - 1);
  static const long long h512 = fold_lane(512 + 63), l512 = fold_lane(512 - 1);
  const FoldConstants& k = fold_constants();
  const __m512i k2048 = _mm512_set_epi64(l2048, h2048, l2048, h2048, l2048, h2048, l2048, h2048);
  const __m512i k512 = _mm512_set_epi64(l512, h512, l512, h512, l512, h512, l512, h512);
  __m512i z0 = _mm512_xor_si512(load512(p), _mm512_zextsi128_si512(_mm_cvtsi32_si128(static_cast<int>(c))));
  __m512i z1 = load512(p + 64), z2 = load512(p + 128), z3 = load512(p + 192);
  p += 256;
  size -= 256;
  while (size >= 256) {
    z0 = fold512(z0, k2048, load512(p));
    z1 = fold512(z1, k2048, load512(p + 64));
    z2 = fold512(z2, k2048, load512(p + 128));
    z3 = fold512(z3, k2048, load512(p + 192));
    p += 256;
    size -= 256;
  }
  __m512i z = fold512(fold512(fold512(z0, k512, z1), k512, z2), k512, z3);
  while (size >= 64) {
    z = fold512(z, k512, load512(p));
    p += 64;
    size -= 64;
  }
  alignas(64) __m128i lanes[4];
  _mm512_store_si512(lanes, z);
  __m128i x = fold(fold(fold(lanes[0], k.by1, lanes[1]), k.by1, lanes[2]), k.by1, lanes[3]);
  while (size >= 16) {
    x = fold(x, k.by1, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
    p += 16;
    size -= 16;
  }
  alignas(16) unsigned char rest[16];
  _mm_store_si128(reinterpret_cast<__m128i*>(rest), x);
  return crc32_tables(crc32_tables(0, rest, 16), p, size);
}

enum class CrcKernel { kTables, kClmul, kVpclmul };

CrcKernel best_kernel() {
  static const CrcKernel kernel = [] {
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("vpclmulqdq")) return CrcKernel::kVpclmul;
    if (__builtin_cpu_supports("pclmul")) return CrcKernel::kClmul;
    return CrcKernel::kTables;
  }();
  return kernel;
}
#endif

}  // namespace

uint32_t crc32_update(uint32_t crc, const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
#ifdef AUVKIT_CRC32_CLMUL
  if (size >= 256) {
    switch (best_kernel()) {
      case CrcKernel::kVpclmul:
        return ~crc32_vpclmul(~crc, p, size);
      case CrcKernel::kClmul:
        return ~crc32_clmul(~crc, p, size);
      case CrcKernel::kTables:
        break;
    }
  }
#endif
  return ~crc32_tables(~crc, p, size);
}

// With the CRC's pre- and post-inversion, crc(A||B) = crc(A) * x^(8|B|) mod P  xor  crc(B): the
// inversions of A's register are shifted through B's zero-extended length, B's own are already in crc(B).
uint32_t crc32_combine(uint32_t crc_a, uint32_t crc_b, uint64_t size_b) {
  return multiply_mod_p(x_pow_mod_p(8 * size_b), crc_a) ^ crc_b;
}

namespace detail {
std::vector<std::string_view> crc32_kernels() {
  std::vector<std::string_view> kernels{"tables"};
#ifdef AUVKIT_CRC32_CLMUL
  if (best_kernel() != CrcKernel::kTables) kernels.push_back("clmul");
  if (best_kernel() == CrcKernel::kVpclmul) kernels.push_back("vpclmul");
#endif
  return kernels;
}

uint32_t crc32_update_using(std::string_view kernel, uint32_t crc, const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
#ifdef AUVKIT_CRC32_CLMUL
  // The vector kernels need one full stride; below it they share the table code anyway.
  if (kernel == "vpclmul" && size >= 256) return ~crc32_vpclmul(~crc, p, size);
  if (kernel == "clmul" && size >= 64) return ~crc32_clmul(~crc, p, size);
#endif
  (void)kernel;
  return ~crc32_tables(~crc, p, size);
}
}  // namespace detail

namespace {
uint32_t x_pow_mod_p(uint64_t n) {
  static const std::array<uint32_t, 67> powers = make_powers();
  uint32_t x_pow = 1u << 31;  // x^0
  // x^n = product of x^(2^k) over the set bits k of n.
  for (size_t k = 0; n != 0; n >>= 1, ++k) {
    if (n & 1u) x_pow = multiply_mod_p(powers[k], x_pow);
  }
  return x_pow;
}
}  // namespace

}  // namespace auvkit::log
