// Hand-built voxel sets with attributes for the writers' tests: the voxels split into several
// tiles (z-y-x tile order, bricks sorted in each), every attribute a known function of the
// voxel's position, laid out by the TileAttributes rule (voxel n of a tile = the n-th set bit of
// its bricks in order) computed here independently of the writers.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "topovox/voxel_set.h"

namespace topovox::test {

// A small grid off the origin with a fractional voxel size (the attribute format tests' grid).
inline Grid small_grid() {
  Grid g;
  g.origin = {-1, 2, 10};
  g.voxel_size = 0.25;
  g.dims = {40, 24, 33};
  return g;
}

using Voxel = std::array<int64_t, 3>;

// The values a voxel carries in these sets.
struct VoxelValues {
  uint32_t color;
  uint32_t material;
  std::array<float, 3> normal;
  uint32_t geometry;
  uint32_t primitive;
};

// The default values: each a different function of position, some with kNoIndex.
inline VoxelValues values_at(const Voxel& v) {
  const auto [i, j, k] = v;
  VoxelValues x;
  x.color = uint32_t((i * 37 + 5) & 0xFF) | uint32_t((j * 53 + 11) & 0xFF) << 8 |
            uint32_t((k * 71 + 17) & 0xFF) << 16 | uint32_t(255 - (i + j + k) % 7) << 24;
  x.material = uint32_t((i + 2 * j + 3 * k) % 5);
  const double n[3] = {double(i + 1), double(j - 3), double(k + 2)};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  x.normal = {float(n[0] / len), float(n[1] / len), float(n[2] / len)};
  x.geometry = (i + j) % 4 == 3 ? kNoIndex : uint32_t((i + j) % 4);
  x.primitive = x.geometry == kNoIndex ? kNoIndex : uint32_t(i * 1000 + j * 10 + k);
  return x;
}

// `voxels` (inside `grid`) cut into tiles of `tile` voxels, with the attributes of `which`.
inline VoxelSet attributed_set(const Grid& grid, const std::set<Voxel>& voxels,
                               const AttributeSet& which, int64_t tile = 16,
                               const std::function<VoxelValues(const Voxel&)>& values = values_at) {
  // tile (z, y, x) -> brick (z, y, x) -> mask
  using Key = std::tuple<int64_t, int64_t, int64_t>;
  std::map<Key, std::map<Key, Brick>> tiles;
  for (const Voxel& v : voxels) {
    const Key t{v[2] / tile, v[1] / tile, v[0] / tile};
    const Key b{v[2] >> 3, v[1] >> 3, v[0] >> 3};
    Brick& brick = tiles[t][b];
    brick.coord = {int32_t(v[0] >> 3), int32_t(v[1] >> 3), int32_t(v[2] >> 3)};
    brick.set(int(v[0] & 7), int(v[1] & 7), int(v[2] & 7));
  }
  VoxelSet set(grid);
  for (auto& [t, bricks] : tiles) {
    TileBricks tb;
    tb.tile = {int32_t(std::get<2>(t)), int32_t(std::get<1>(t)), int32_t(std::get<0>(t))};
    for (auto& [key, brick] : bricks) {
      tb.bricks.push_back(brick);
      for (int lz = 0; lz < 8; ++lz)
        for (int bit = 0; bit < 64; ++bit) {
          if (!((brick.mask[size_t(lz)] >> bit) & 1)) continue;
          const VoxelValues x = values({brick.coord.x * 8 + (bit & 7),
                                        brick.coord.y * 8 + (bit >> 3), brick.coord.z * 8 + lz});
          TileAttributes& a = tb.attributes;
          if (which.color) a.color.push_back(x.color);
          if (which.material) a.material.push_back(x.material);
          if (which.normal) a.normal.insert(a.normal.end(), x.normal.begin(), x.normal.end());
          if (which.primitive) {
            a.geometry.push_back(x.geometry);
            a.primitive.push_back(x.primitive);
          }
        }
    }
    set.append(std::move(tb));
  }
  return set;
}

// Scattered voxels over a small grid, a full brick among them, deterministic.
inline std::set<Voxel> scattered_voxels(const Grid& grid, int count, uint32_t seed) {
  std::set<Voxel> out;
  uint64_t s = seed * 0x9E3779B97F4A7C15ull + 1;
  const auto next = [&](int64_t n) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return int64_t((s >> 33) % uint64_t(n));
  };
  for (int n = 0; n < count; ++n)
    out.insert({next(grid.dims[0]), next(grid.dims[1]), next(grid.dims[2])});
  for (int64_t i = 8; i < 16; ++i)
    for (int64_t j = 0; j < 8; ++j)
      for (int64_t k = 8; k < 16; ++k)
        if (i < grid.dims[0] && j < grid.dims[1] && k < grid.dims[2]) out.insert({i, j, k});
  return out;
}

inline AttributeSet all_attributes() {
  return {true, true, true, true};
}

// The attributes named in `list` ("color", "material,normal", ...).
inline AttributeSet attributes(const char* list) {
  return parse_attributes(list).value();
}

// Every voxel of the box [lo, hi) per axis.
inline std::set<Voxel> box_voxels(const Voxel& lo, const Voxel& hi) {
  std::set<Voxel> out;
  for (int64_t i = lo[0]; i < hi[0]; ++i)
    for (int64_t j = lo[1]; j < hi[1]; ++j)
      for (int64_t k = lo[2]; k < hi[2]; ++k) out.insert({i, j, k});
  return out;
}

// values_at with the colour given by `colour`.
inline std::function<VoxelValues(const Voxel&)> with_color(
    std::function<uint32_t(const Voxel&)> colour) {
  return [colour](const Voxel& v) {
    VoxelValues x = values_at(v);
    x.color = colour(v);
    return x;
  };
}

}  // namespace topovox::test
