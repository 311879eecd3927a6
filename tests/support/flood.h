// k-separation checked by flood fill, for shapes known by an inside test rather than a mesh
// (analytic primitives, subdivision limit surfaces, tubes): written here, independent of the
// library's engines.
#pragma once

#include <array>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <utility>
#include <vector>

#include "topovox/voxel_set.h"

namespace topovox::test {

// A flood from the grid's border through the voxels outside the result, with k-adjacency
// (6, 18 or 26). leak(i, j, k) says whether a reached voxel is a leak (it lies inside);
// inside(i, j, k) whether a voxel is inside. Returns the number of leaks reached, and the number
// of inside voxels outside the result that the flood could not reach.
template <typename Leak, typename Inside>
std::pair<uint64_t, uint64_t> flood_leaks(const Grid& g, const VoxelSet& v, int k, Leak leak,
                                          Inside inside) {
  const VoxelLookup in(v);
  const int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::vector<uint8_t> seen(size_t(nx * ny * nz), 0);
  auto id = [&](int64_t i, int64_t j, int64_t l) { return size_t((l * ny + j) * nx + i); };
  std::deque<std::array<int64_t, 3>> q;
  for (int64_t l = 0; l < nz; ++l)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i)
        if ((i == 0 || j == 0 || l == 0 || i == nx - 1 || j == ny - 1 || l == nz - 1) &&
            !in.contains(i, j, l)) {
          seen[id(i, j, l)] = 1;
          q.push_back({i, j, l});
        }
  uint64_t leaks = 0;
  while (!q.empty()) {
    const auto [i, j, l] = q.front();
    q.pop_front();
    leaks += leak(i, j, l);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int n = std::abs(dx) + std::abs(dy) + std::abs(dz);
          if (n == 0 || (k == 6 && n > 1) || (k == 18 && n > 2)) continue;
          const int64_t a = i + dx, b = j + dy, c = l + dz;
          if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
          if (seen[id(a, b, c)] || in.contains(a, b, c)) continue;
          seen[id(a, b, c)] = 1;
          q.push_back({a, b, c});
        }
  }
  uint64_t inner = 0;
  for (int64_t l = 0; l < nz; ++l)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i)
        inner += !seen[id(i, j, l)] && !in.contains(i, j, l) && inside(i, j, l);
  return {leaks, inner};
}

}  // namespace topovox::test
