// pack_rgba8's sRGB encoding through a table, inline: the attribute pass packs a colour per voxel
// without a call (attributes.cpp builds the table and defines the public pack_rgba8 with it).
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace topovox::detail {

// A linear colour r, g, b, a in one SSE register (GCC and Clang vector extension): the per-voxel
// colour stays in registers from the texel loads to the packing.
using RgbaLanes = float __attribute__((vector_size(16)));
using Int32Lanes = int32_t __attribute__((vector_size(16)));

// Whether every lane of a compare's mask is true (one movemask where there is SSE2).
[[gnu::always_inline]] inline bool all_lanes(Int32Lanes mask) {
#ifdef __SSE2__
  return __builtin_ia32_pmovmskb128(std::bit_cast<char __attribute__((vector_size(16)))>(mask)) ==
         0xFFFF;
#else
  return (mask[0] & mask[1] & mask[2] & mask[3]) == -1;
#endif
}

// A linear channel in [0, 1] as its rounded byte, halves up (NaN and below 0: 0, above 1: 255).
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
// 0 and share one entry, 1 has its own: 13 KB, not 130, and no branch on the value (rgba8: the
// clamp and the indices of all four channels at once, in one SSE register).
class SrgbBytes {
 public:
  SrgbBytes();
  static uint32_t byte(float c);  // directly, with linear_to_srgb
  // pack_rgba8 of a linear colour: the clamp (NaN and below 0: 0, above 1: 1) and the bucket
  // indices four wide, then one bucket per colour channel; alpha as linear_byte.
  uint32_t rgba8(RgbaLanes c) const {
    auto select = [](Int32Lanes mask, Int32Lanes a, Int32Lanes b) {
      return (mask & a) | (~mask & b);
    };
    auto as_ints = [](RgbaLanes v) { return std::bit_cast<Int32Lanes>(v); };
    const RgbaLanes zero{0, 0, 0, 0}, one{1, 1, 1, 1};
    const RgbaLanes positive =
        std::bit_cast<RgbaLanes>(select(c > zero, as_ints(c), as_ints(zero)));
    const RgbaLanes x =
        std::bit_cast<RgbaLanes>(select(positive < one, as_ints(positive), as_ints(one)));
    // Bucket 0 (denormals) and every other below first_ give 0: they share entry 0 (first_ > 0).
    const Int32Lanes below = Int32Lanes{} + int32_t(first_ - 1);
    const Int32Lanes top = as_ints(x) >> int32_t(kShift);
    const Int32Lanes index = select(top > below, top, below) - below;
    // The three colour buckets side by side: the byte is base + (x >= next), four wide, alpha
    // in lane 3 (next never: its compare is false). A table with a direct bucket (none in
    // practice) takes the scalar way.
    if (has_direct_) [[unlikely]]
      return direct(x);
    const Bucket& r = buckets_[size_t(index[0])];
    const Bucket& g = buckets_[size_t(index[1])];
    const Bucket& b = buckets_[size_t(index[2])];
    const RgbaLanes next{r.next, g.next, b.next, kNever};
    const Int32Lanes base{int32_t(r.base), int32_t(g.base), int32_t(b.base),
                          int32_t(double(x[3] * 255.0f) + 0.5)};  // linear_byte (x is clamped)
    // A true compare is -1: subtracting it adds one.
    const Int32Lanes bytes = base - (x >= next);
    using ByteLanes = uint8_t __attribute__((vector_size(16)));
    const ByteLanes all = std::bit_cast<ByteLanes>(bytes);
    // The low byte of each lane into the first four (GCC 12 and Clang both have this builtin).
    const ByteLanes low =
        __builtin_shufflevector(all, all, 0, 4, 8, 12, 0, 4, 8, 12, 0, 4, 8, 12, 0, 4, 8, 12);
    uint32_t out;
    std::memcpy(&out, &low, sizeof out);
    return out;
  }

 private:
  static constexpr uint32_t kShift = 16;                   // 1 sign, 8 exponent, 7 mantissa bits
  static constexpr uint32_t kBuckets = 0x3F800000u >> 16;  // the floats in [0, 1)
  static constexpr uint32_t kDirect = 0xFFFFFFFFu;
  static constexpr float kNever = std::numeric_limits<float>::infinity();
  struct Bucket {
    float next;
    uint32_t base;
  };
  // rgba8 of a clamped colour bucket by bucket, with byte for a direct bucket (out of line).
  [[gnu::noinline]] uint32_t direct(RgbaLanes x) const {
    const Int32Lanes below = Int32Lanes{} + int32_t(first_ - 1);
    const Int32Lanes top = std::bit_cast<Int32Lanes>(x) >> int32_t(kShift);
    auto channel = [&](int k) {
      const int32_t i = std::max(top[k], below[k]) - below[k];
      const Bucket& b = buckets_[size_t(i)];
      if (b.base == kDirect) return byte(x[k]);
      return b.base + uint32_t(x[k] >= b.next);
    };
    return channel(0) | channel(1) << 8 | channel(2) << 16 | linear_byte(x[3]) << 24;
  }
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
  bool has_direct_ = false;  // some bucket is kDirect
  uint32_t first_ = 0;       // the first bucket of its own: every float below it gives byte 0
  std::vector<Bucket> buckets_;
};

const SrgbBytes& srgb_bytes();  // built on first use

// rgba8 remembering its last input: neighbouring voxels often have the very same linear colour
// (a flat stretch of texture), and then the packing is one compare. Exact: rgba8 depends only on
// the bits of its input.
class LastRgba8 {
 public:
  explicit LastRgba8(const SrgbBytes& srgb) : srgb_(srgb), packed_(srgb.rgba8(last_)) {}
  uint32_t operator()(RgbaLanes c) {
    // The bits compared in registers (a compare through memory stalls on the store forwarding).
    if (!all_lanes(std::bit_cast<Int32Lanes>(c) == std::bit_cast<Int32Lanes>(last_)))
      last_ = c, packed_ = srgb_.rgba8(c);
    return packed_;
  }

 private:
  const SrgbBytes& srgb_;
  RgbaLanes last_{0, 0, 0, 0};
  uint32_t packed_;
};

}  // namespace topovox::detail
