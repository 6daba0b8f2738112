// Adaptive binary range coder and the integer models built on it (not installed), for the
// 3.0 "compact" layout (docs/format.md, "Compact").
//
// The coder is the carry-less-by-caching range coder of LZMA (Pavlov; the scheme of
// Schindler's and Subbotin's range coders, after Martin 1979 "Range encoding"): a 32-bit
// range, 11-bit probabilities adapted by 1/32 of the error after every bit (LZMA's; compact
// 3.0) or 15-bit ones adapted faster while a model is young and slower once it is not
// (compact 3.1: a near-certain bit then costs 0.0014-0.003 bits instead of 0.022, which is
// most of what the many almost-deterministic decisions of the integer binarization cost),
// bytes emitted high first with one cached byte to absorb carries. Uniform values in
// [0, n) take log2(n) bits by dividing the range (n <= 2^16 per call; larger n in two parts).
//
// Integers are binarized Elias-gamma style: the bit length n of the value (0 for 0) as a
// 6-bit binary tree of adaptive bits, then the bit below the leading one adaptively (per
// n), the rest at probability 1/2. Signed values: the magnitude, then an adaptive sign
// bit when it is not 0. A model is a context: the caller keeps one per kind of value (and
// per conditioning bucket), and the encoder and decoder must pick the same ones.
//
// Safety: the decoder reads through a bounds-checked cursor; bytes past the end read as
// 0 and set overrun(), so a truncated or hostile stream decodes to garbage values (which
// the caller range-checks) and is then refused once by finish(), never read out of bounds.
// finish() also requires that the stream was consumed exactly (the encoder's flush writes
// exactly the bytes its decoder reads) and began with the coder's 0 byte.
#pragma once

#include <bit>
#include <cstdint>
#include <vector>

namespace semisimp::format::detail {

/// Probability precisions: LZMA's 11 bits (compact 3.0) and 15 bits (3.1).
inline constexpr uint32_t kProbBits = 11, kProbBits31 = 15;
inline constexpr uint32_t kProbShift = 5, kRangeTop = 1u << 24;
/// Every adaptive bit costs at least -log2(1 - 31 / 2^bits) (the probability stops 31/2^bits
/// short of 1 at rate 1/32; at 1/64 it stops 63/2^bits short, and 3.1's 1/16 phase is too
/// short to come near it): > 1/46 bit at 11 bits, > 1/735 bit at 15, so n adaptive
/// decisions take at least n / 46 (n / 735) bits of stream. A decoder bounds counts with
/// this before allocating.
inline constexpr uint64_t max_adaptive_bits_per_byte(uint32_t prob_bits) { return prob_bits <= kProbBits ? 8 * 46 : 8 * 735; }
inline constexpr uint64_t kMaxAdaptiveBitsPerByte = max_adaptive_bits_per_byte(kProbBits);

/// An adaptive bit's probability of 0, kept at 16 bits (the coder uses its top prob_bits).
struct BitModel {
  uint16_t p = 1u << 15;
  uint16_t seen = 0;  ///< 3.1: decisions coded so far (capped), which sets the adaptation rate
};
/// 3.1's adaptation rate (the 1/2^shift of the error a probability moves by): fast while a
/// model is young, slower once it has seen enough (measured on the builder's hierarchies,
/// endpoint placement: 0.6 % smaller files than 1/32 throughout on the bunny, 1.9 % on the
/// cow; 1/16 or 1/64 throughout are worse on one of them).
inline constexpr uint32_t kYoungDecisions = 32, kGrownDecisions = 256;
inline uint32_t adapt_shift(BitModel& m) {
  const uint32_t s = m.seen < kYoungDecisions ? 4 : m.seen < kGrownDecisions ? 5 : 6;
  if (m.seen < 0xFFFF) ++m.seen;
  return s;
}

/// The adaptive integer model (see above): 64 tree nodes for the bit length (lengths 0-32
/// are valid), one model per length for the bit below the leading one, and the sign.
struct UintModel {
  BitModel length[64];
  BitModel second[33];
  BitModel sign;
};
inline constexpr uint32_t kMaxValueBits = 32;

class RangeEncoder {
 public:
  explicit RangeEncoder(uint32_t prob_bits = kProbBits) : bits_(prob_bits) {}
  void bit(BitModel& m, uint32_t b) {
    uint32_t p = uint32_t(m.p) >> (16 - bits_);
    const uint32_t bound = (range_ >> bits_) * p, shift = bits_ == kProbBits ? kProbShift : adapt_shift(m);
    if (!b) {
      range_ = bound;
      p += ((1u << bits_) - p) >> shift;
    } else {
      low_ += bound;
      range_ -= bound;
      p -= p >> shift;
    }
    m.p = uint16_t(p << (16 - bits_));
    normalize();
  }
  /// `count` bits of v, high first, at probability 1/2.
  void direct(uint32_t v, uint32_t count) {
    while (count--) {
      range_ >>= 1;
      if ((v >> count) & 1) low_ += range_;
      normalize();
    }
  }
  /// v in [0, n), n >= 1, each value equally likely.
  void uniform(uint32_t v, uint32_t n) {
    if (n > 65536) {
      const uint32_t hi_n = ((n - 1) >> 16) + 1, hi = v >> 16;
      uniform_small(hi, hi_n);
      uniform_small(v & 0xFFFF, hi + 1 < hi_n ? 65536 : n - (hi << 16));
      return;
    }
    uniform_small(v, n);
  }
  void uint(UintModel& m, uint32_t v) {
    const uint32_t n = uint32_t(std::bit_width(v));
    uint32_t node = 1;
    for (int i = 5; i >= 0; --i) {
      const uint32_t b = (n >> i) & 1;
      bit(m.length[node], b);
      node = 2 * node + b;
    }
    if (n >= 2) {
      bit(m.second[n], (v >> (n - 2)) & 1);
      direct(v, n - 2);
    }
  }
  void sint(UintModel& m, int64_t v) {
    const uint32_t mag = uint32_t(v < 0 ? -v : v);
    uint(m, mag);
    if (mag) bit(m.sign, v < 0 ? 1 : 0);
  }
  /// Ends the stream; the encoder is then empty again.
  std::vector<uint8_t> finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    std::vector<uint8_t> out = std::move(out_);
    *this = RangeEncoder(bits_);
    return out;
  }

 private:
  void uniform_small(uint32_t v, uint32_t n) {
    if (n <= 1) return;
    range_ /= n;
    low_ += uint64_t(range_) * v;
    normalize();
  }
  void normalize() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  void shift_low() {
    if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = uint8_t(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_.push_back(uint8_t(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = uint8_t(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  uint32_t bits_ = kProbBits;
  std::vector<uint8_t> out_;
};

class RangeDecoder {
 public:
  RangeDecoder() = default;
  RangeDecoder(const uint8_t* data, size_t size, uint32_t prob_bits = kProbBits) : p_(data), end_(data + size), bits_(prob_bits) {
    first_ = next();
    for (int i = 0; i < 4; ++i) code_ = code_ << 8 | next();
  }
  bool overrun() const { return overrun_; }
  /// The stream was well formed and consumed exactly.
  bool finish() const { return !overrun_ && !bad_ && first_ == 0 && p_ == end_; }

  uint32_t bit(BitModel& m) {
    uint32_t p = uint32_t(m.p) >> (16 - bits_);
    const uint32_t bound = (range_ >> bits_) * p, shift = bits_ == kProbBits ? kProbShift : adapt_shift(m);
    uint32_t b;
    if (code_ < bound) {
      range_ = bound;
      p += ((1u << bits_) - p) >> shift;
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      p -= p >> shift;
      b = 1;
    }
    m.p = uint16_t(p << (16 - bits_));
    normalize();
    return b;
  }
  uint32_t direct(uint32_t count) {
    uint32_t v = 0;
    while (count--) {
      range_ >>= 1;
      uint32_t b = 0;
      if (code_ >= range_) {
        code_ -= range_;
        b = 1;
      }
      v = v << 1 | b;
      normalize();
    }
    return v;
  }
  /// A value in [0, n); a stream that says otherwise is marked bad (finish() fails) and
  /// n - 1 is returned.
  uint32_t uniform(uint32_t n) {
    if (n > 65536) {
      const uint32_t hi_n = ((n - 1) >> 16) + 1, hi = uniform_small(hi_n);
      return hi << 16 | uniform_small(hi + 1 < hi_n ? 65536 : n - (hi << 16));
    }
    return uniform_small(n);
  }
  /// A value of at most 32 bits; a longer length marks the stream bad and gives 0.
  uint32_t uint(UintModel& m) {
    uint32_t node = 1;
    for (int i = 0; i < 6; ++i) node = 2 * node + bit(m.length[node]);
    const uint32_t n = node - 64;
    if (n > kMaxValueBits) {
      bad_ = true;
      return 0;
    }
    if (n == 0) return 0;
    if (n == 1) return 1;
    const uint32_t second = bit(m.second[n]);
    return uint32_t((uint64_t(2 | second) << (n - 2)) | direct(n - 2));
  }
  int64_t sint(UintModel& m) {
    const int64_t mag = uint(m);
    if (mag && bit(m.sign)) return -mag;
    return mag;
  }

 private:
  uint32_t uniform_small(uint32_t n) {
    if (n <= 1) return 0;
    range_ /= n;
    uint32_t v = code_ / range_;
    if (v >= n) {
      bad_ = true;
      v = n - 1;
    }
    code_ -= range_ * v;
    normalize();
    return v;
  }
  uint8_t next() {
    if (p_ == end_) {
      overrun_ = true;
      return 0;
    }
    return *p_++;
  }
  void normalize() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = code_ << 8 | next();
    }
  }

  const uint8_t* p_ = nullptr;
  const uint8_t* end_ = nullptr;
  uint32_t range_ = 0xFFFFFFFFu, code_ = 0;
  uint32_t bits_ = kProbBits;
  uint8_t first_ = 0;
  bool overrun_ = false, bad_ = false;
};

}  // namespace semisimp::format::detail
