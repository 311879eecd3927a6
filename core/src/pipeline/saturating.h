// Byte and count arithmetic that cannot wrap: estimates of what a job needs saturate at
// UINT64_MAX (always over any budget) instead of overflowing into a small number.
#pragma once

#include <cstdint>
#include <limits>

namespace topovox::detail {

inline constexpr uint64_t kSaturated = std::numeric_limits<uint64_t>::max();

inline uint64_t sat_add(uint64_t a, uint64_t b) {
  return a > kSaturated - b ? kSaturated : a + b;
}

inline uint64_t sat_mul(uint64_t a, uint64_t b) {
  return b != 0 && a > kSaturated / b ? kSaturated : a * b;
}

}  // namespace topovox::detail
