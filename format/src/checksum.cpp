// CRC-32C (Castagnoli polynomial 0x82F63B78, reflected), slicing-by-8.
//
// CRC-32C detects every error burst up to 32 bits, so any single-byte change of a header,
// table, section or chunk is caught. Slicing-by-8 processes 8 bytes per step with eight
// 256-entry tables (~1 cycle per byte), fast enough that verifying never dominates a
// decode; the tables are built once, at first use, thread-safely (function-local static).
// On x86-64 with SSE4.2 the crc32 instruction computes the same CRC ~8x faster; it is
// chosen at run time, so the library still runs on any x86-64.
#include <array>
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <nmmintrin.h>
#define SEMISIMP_CRC_HW 1
#endif

#include "internal.h"

namespace semisimp::format {
namespace {

struct Tables {
  std::array<std::array<uint32_t, 256>, 8> t;
  Tables() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0x82F63B78u & (0u - (c & 1u)));
      t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
      for (size_t s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xff];
  }
};

const Tables& tables() {
  static const Tables instance;
  return instance;
}

#ifdef SEMISIMP_CRC_HW
__attribute__((target("sse4.2"))) uint32_t crc32c_hw(const uint8_t* data, size_t size, uint32_t seed) {
  uint64_t c = ~seed;
  while (size >= 8) {
    uint64_t v;
    std::memcpy(&v, data, 8);
    c = _mm_crc32_u64(c, v);
    data += 8;
    size -= 8;
  }
  uint32_t c32 = uint32_t(c);
  while (size--) c32 = _mm_crc32_u8(c32, *data++);
  return ~c32;
}

bool have_hw() {
  static const bool yes = __builtin_cpu_supports("sse4.2");
  return yes;
}
#endif

}  // namespace

uint32_t crc32c(const uint8_t* data, size_t size, uint32_t seed) {
#ifdef SEMISIMP_CRC_HW
  if (have_hw()) return crc32c_hw(data, size, seed);
#endif
  const auto& t = tables().t;
  uint32_t c = ~seed;
  while (size >= 8) {
    uint32_t lo, hi;
    std::memcpy(&lo, data, 4);
    std::memcpy(&hi, data + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xff] ^ t[6][(lo >> 8) & 0xff] ^ t[5][(lo >> 16) & 0xff] ^ t[4][lo >> 24] ^
        t[3][hi & 0xff] ^ t[2][(hi >> 8) & 0xff] ^ t[1][(hi >> 16) & 0xff] ^ t[0][hi >> 24];
    data += 8;
    size -= 8;
  }
  while (size--) c = (c >> 8) ^ t[0][(c ^ *data++) & 0xff];
  return ~c;
}

}  // namespace semisimp::format
