// The candidate voxels of a primitive in a tile: a superset of the voxels its surface passes
// through, for the engines that test voxel by voxel (foam, short rays).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "pipeline/lattice.h"
#include "pipeline/tiling.h"

namespace topovox::detail {

// Calls f(x, y, z) for every voxel of the box [origin, origin + size) within the bounds of
// triangle tri (+ kBinMargin) whose closed box meets the triangle's plane (with a relative
// tolerance): a superset of the voxels the triangle passes through. A triangle of zero area
// gives every voxel of its bounds.
template <typename F>
void for_each_voxel_near_triangle(const LatticeGeometry& g, const uint32_t tri[3],
                                  const std::array<int64_t, 3>& origin,
                                  const std::array<int32_t, 3>& size, F&& f) {
  const auto a = g.vertex(tri[0]), b = g.vertex(tri[1]), c = g.vertex(tri[2]);
  int64_t l[3], h[3];
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({a[i], b[i], c[i]}), hi = std::max({a[i], b[i], c[i]});
    l[i] = std::max<int64_t>(origin[i], int64_t(std::floor(lo - kBinMargin)));
    h[i] = std::min<int64_t>(origin[i] + size[i] - 1, int64_t(std::floor(hi + kBinMargin)));
    if (l[i] > h[i]) return;
  }
  const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
  const double d = -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]);
  const double r = 0.5 * (std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]));
  for (int64_t z = l[2]; z <= h[2]; ++z)
    for (int64_t y = l[1]; y <= h[1]; ++y)
      for (int64_t x = l[0]; x <= h[0]; ++x) {
        const double dist =
            n[0] * (double(x) + 0.5) + n[1] * (double(y) + 0.5) + n[2] * (double(z) + 0.5) + d;
        if (r == 0 || std::fabs(dist) <= r * (1 + 1e-6) + 1e-9) f(x, y, z);
      }
}

// Calls f(x, y, z) for every voxel of the box [origin, origin + size) within the shape's bounds
// whose closed box the shape's surface may meet (Primitive::may_meet, tried on 8^3 bricks first).
template <typename F>
void for_each_voxel_near_shape(const LatticeGeometry& g, const LatticeShape& s,
                               const std::array<int64_t, 3>& origin,
                               const std::array<int32_t, 3>& size, F&& f) {
  int64_t l[3], h[3];
  for (int a = 0; a < 3; ++a) {
    l[a] = std::max<int64_t>(origin[a], int64_t(std::floor(s.lo[a])));
    h[a] = std::min<int64_t>(origin[a] + size[a] - 1, int64_t(std::floor(s.hi[a])));
    if (l[a] > h[a]) return;
  }
  auto meets = [&](int64_t x, int64_t y, int64_t z, int64_t n) {
    const double lo[3] = {double(x), double(y), double(z)};
    const double hi[3] = {double(x + n), double(y + n), double(z + n)};
    return s.prim->may_meet(g.world_box(lo, hi));
  };
  for (int64_t bz = l[2] & ~int64_t{7}; bz <= h[2]; bz += 8)
    for (int64_t by = l[1] & ~int64_t{7}; by <= h[1]; by += 8)
      for (int64_t bx = l[0] & ~int64_t{7}; bx <= h[0]; bx += 8) {
        if (!meets(bx, by, bz, 8)) continue;
        for (int64_t z = std::max(bz, l[2]); z <= std::min(bz + 7, h[2]); ++z)
          for (int64_t y = std::max(by, l[1]); y <= std::min(by + 7, h[1]); ++y)
            for (int64_t x = std::max(bx, l[0]); x <= std::min(bx + 7, h[0]); ++x)
              if (meets(x, y, z, 1)) f(x, y, z);
      }
}

}  // namespace topovox::detail
