#include "topovox/attributes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "attributes/srgb_bytes.h"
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

namespace detail {

SrgbBytes::SrgbBytes() {
  while (byte(value(((first_ + 1) << kShift) - 1)) == 0) ++first_;
  buckets_.push_back({kNever, 0});  // every float below bucket first_
  for (uint32_t i = first_; i < kBuckets; ++i) {
    const uint32_t first = i << kShift, last = first + (1u << kShift) - 1;
    const uint32_t at_first = byte(value(first)), at_last = byte(value(last));
    Bucket& b = buckets_.emplace_back(Bucket{kNever, at_first});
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
  buckets_.push_back({kNever, 255});  // 1
  for (const Bucket& b : buckets_) has_direct_ = has_direct_ || b.base == kDirect;
}

uint32_t SrgbBytes::byte(float c) {
  return linear_byte(linear_to_srgb(c));
}

const SrgbBytes& srgb_bytes() {
  static const SrgbBytes table;
  return table;
}

}  // namespace detail

uint32_t pack_rgba8(const std::array<float, 4>& rgba) {
  detail::RgbaLanes c;
  std::memcpy(&c, rgba.data(), sizeof c);
  return detail::srgb_bytes().rgba8(c);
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
