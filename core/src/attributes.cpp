#include "topovox/attributes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "topovox/scene.h"

namespace topovox {

std::optional<AttributeSet> parse_attributes(std::string_view text, std::string* error) {
  AttributeSet set;
  if (text.empty() || text == "none") return set;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view word = text.substr(start, comma - start);
    bool* flag = word == "color"       ? &set.color
                 : word == "material"  ? &set.material
                 : word == "normal"    ? &set.normal
                 : word == "primitive" ? &set.primitive
                                       : nullptr;
    if (!flag || *flag) {
      if (error)
        *error = std::string(flag ? "repeated" : "unknown") + " attribute '" + std::string(word) +
                 "' (color, material, normal, primitive)";
      return std::nullopt;
    }
    *flag = true;
    start = comma + 1;
  }
  return set;
}

std::string attributes_name(const AttributeSet& set) {
  std::string out;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!out.empty()) out += ',';
    out += name;
  };
  add(set.color, "color");
  add(set.material, "material");
  add(set.normal, "normal");
  add(set.primitive, "primitive");
  return out.empty() ? "none" : out;
}

float srgb_to_linear(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

namespace {
uint32_t to_byte(float c) {
  if (!(c > 0)) return 0;  // also NaN
  // lround of a non-negative float: in double, + 0.5 is exact, and truncation rounds half up.
  return uint32_t(double(std::min(c, 1.0f) * 255.0f) + 0.5);
}

// to_byte(linear_to_srgb(c)) without the pow, the same for every input. The function is
// non-decreasing in c (checked for every float in [0, 1]), and over a bucket of floats that share
// their exponent and top 7 mantissa bits (1/128 relative width; a byte step is at least 1/112
// relative) it rises by at most one: per bucket its byte at the start and the first float of the
// next byte, found once by bisection on the float's bits (the bits of non-negative floats order
// like their values) with linear_to_srgb itself. A bucket with a larger rise (none in practice)
// is computed directly.
class SrgbBytes {
 public:
  SrgbBytes() {
    for (uint32_t i = 0; i < kBuckets; ++i) {
      const uint32_t first = i << kShift, last = first + (1u << kShift) - 1;
      const uint32_t at_first = byte(value(first)), at_last = byte(value(last));
      Bucket& b = buckets_[i];
      b.base = at_first;
      b.next = std::numeric_limits<float>::infinity();
      if (at_last == at_first) continue;
      if (at_last != at_first + 1) {
        b.base = kDirect;
        continue;
      }
      uint32_t lo = first, hi = last;  // byte(lo) == base < byte(hi)
      while (hi - lo > 1) {
        const uint32_t mid = lo + (hi - lo) / 2;
        (byte(value(mid)) > at_first ? hi : lo) = mid;
      }
      b.next = value(hi);
    }
  }
  uint32_t operator()(float c) const {
    if (!(c > 0)) return 0;  // also NaN
    if (c >= 1) return 255;
    const Bucket& b = buckets_[bits(c) >> kShift];
    if (b.base == kDirect) [[unlikely]]
      return byte(c);
    return b.base + uint32_t(c >= b.next);
  }
  static uint32_t byte(float c) { return to_byte(linear_to_srgb(c)); }

 private:
  static constexpr uint32_t kShift = 16;                   // 1 sign, 8 exponent, 7 mantissa bits
  static constexpr uint32_t kBuckets = 0x3F800000u >> 16;  // the floats in [0, 1)
  static constexpr uint32_t kDirect = 0xFFFFFFFFu;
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
  std::vector<Bucket> buckets_ = std::vector<Bucket>(kBuckets);
};

const SrgbBytes& srgb_bytes() {
  static const SrgbBytes table;
  return table;
}

}  // namespace

uint32_t pack_rgba8(const std::array<float, 4>& rgba) {
  const SrgbBytes& srgb = srgb_bytes();
  return srgb(rgba[0]) | srgb(rgba[1]) << 8 | srgb(rgba[2]) << 16 | to_byte(rgba[3]) << 24;
}

std::array<float, 4> unpack_rgba8(uint32_t v) {
  auto ch = [&](int i) { return float((v >> (8 * i)) & 0xFF) / 255.0f; };
  return {srgb_to_linear(ch(0)), srgb_to_linear(ch(1)), srgb_to_linear(ch(2)), ch(3)};
}

uint32_t geometry_index(const Scene& scene, GeometryKind kind, size_t i) {
  const size_t counts[] = {scene.meshes.size(),   scene.instances.size(),
                           scene.analytic.size(), scene.primitives.size(),
                           scene.curves.size(),   scene.subdivision.size()};
  size_t first = 0;
  for (int k = 0; k < int(kind); ++k) first += counts[k];
  return uint32_t(first + i);
}

}  // namespace topovox
