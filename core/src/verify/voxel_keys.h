// Shared by the checks: which k of k-connectivity they take and half of a k-neighbourhood, a voxel
// as text for messages, and keys of bricks for sparse hash maps.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace topovox::verify_detail {

inline bool valid_k(int k) {
  return k == 6 || k == 18 || k == 26;
}

// Half of the k-neighbourhood (offsets later in z, y, x order), so each pair is visited once.
inline std::vector<std::array<int64_t, 3>> half_neighbourhood(int k) {
  std::vector<std::array<int64_t, 3>> offsets;
  for (int64_t dz = -1; dz <= 1; ++dz)
    for (int64_t dy = -1; dy <= 1; ++dy)
      for (int64_t dx = -1; dx <= 1; ++dx) {
        const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
        const bool later = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
        if (!later) continue;
        if ((k == 6 && nonzero == 1) || (k == 18 && nonzero <= 2) || k == 26)
          offsets.push_back({dx, dy, dz});
      }
  return offsets;
}

inline std::string voxel_string(const std::array<int64_t, 3>& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}

// Brick keys for hash maps: 21 bits per axis (brick coordinates are below 2^17, offset by 2^20
// so that small negative coordinates are fine).
inline uint64_t brick_key(int64_t bx, int64_t by, int64_t bz) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  return uint64_t(bz + kOffset) << 42 | uint64_t(by + kOffset) << 21 | uint64_t(bx + kOffset);
}

struct KeyHash {
  size_t operator()(uint64_t k) const { return size_t((k * 0x9E3779B97F4A7C15ull) >> 17); }
};

}  // namespace topovox::verify_detail
