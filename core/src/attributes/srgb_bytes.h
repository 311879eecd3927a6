// pack_rgba8's sRGB encoding through a table, inline: the attribute pass packs a colour per voxel
// without a call (attributes.cpp builds the table and defines the public pack_rgba8 with it).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace topovox::detail {

// A linear channel in [0, 1] as its rounded byte, halves up (alpha's; NaN and below 0: 0, above
// 1: 255).
inline uint32_t linear_byte(float c) {
  const float x = std::min(c > 0 ? c : 0.0f, 1.0f);
  // lround of a non-negative float: in double, + 0.5 is exact, and truncation rounds half up.
  return uint32_t(double(x * 255.0f) + 0.5);
}

// linear_byte(linear_to_srgb(c)) without the pow, the same for every input. The function is
// non-decreasing in c (checked for every float in [0, 1]), and over a bucket of floats that share
// their exponent and top 7 mantissa bits (1/128 relative width; a byte step is at least 1/112
// relative) it rises by at most one: per bucket its byte at the start and the first float of the
// next byte, found once by bisection on the float's bits (the bits of non-negative floats order
// like their values) with linear_to_srgb itself. A bucket with a larger rise (none in practice)
// is computed directly. The buckets below the first that reaches byte 1 (about 1.5e-4) all give
// 0 and share one entry, 1 has its own: 13 KB, not 130, and no branch on the value.
class SrgbBytes {
 public:
  SrgbBytes();
  uint32_t operator()(float c) const {
    const float x = std::min(c > 0 ? c : 0.0f, 1.0f);  // NaN and below 0: 0
    const uint32_t below = first_ - 1;                 // bucket 0 (denormals) gives 0: first_ > 0
    const Bucket& b = buckets_[std::max(bits(x) >> kShift, below) - below];
    if (b.base == kDirect) [[unlikely]]
      return byte(x);
    return b.base + uint32_t(x >= b.next);
  }
  static uint32_t byte(float c);  // directly, with linear_to_srgb

 private:
  static constexpr uint32_t kShift = 16;                   // 1 sign, 8 exponent, 7 mantissa bits
  static constexpr uint32_t kBuckets = 0x3F800000u >> 16;  // the floats in [0, 1)
  static constexpr uint32_t kDirect = 0xFFFFFFFFu;
  static constexpr float kNever = std::numeric_limits<float>::infinity();
  struct Bucket {
    float next;
    uint32_t base;
  };
  static uint32_t bits(float f) {
    uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return b;
  }
  static float value(uint32_t b) {
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
  }
  uint32_t first_ = 0;  // the first bucket of its own: every float below it gives byte 0
  std::vector<Bucket> buckets_;
};

const SrgbBytes& srgb_bytes();  // built on first use

// pack_rgba8 with the table given.
inline uint32_t packed_rgba8(const SrgbBytes& srgb, float r, float g, float b, float a) {
  return srgb(r) | srgb(g) << 8 | srgb(b) << 16 | linear_byte(a) << 24;
}

}  // namespace topovox::detail
