// The service tests' attribute values: each set voxel's colour, material, normal, geometry and
// primitive a different function of its (i, j, k), filled in the order attributes.h defines, so
// that a value delivered at the wrong voxel cannot pass a comparison.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "support/test_meshes.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox::test {

inline uint32_t color_of(int64_t i, int64_t j, int64_t k) {
  return uint32_t(i * 2654435761u) ^ uint32_t(j * 40503u) ^ uint32_t(k << 20) ^ 0x80000000u;
}
inline uint32_t material_of(int64_t i, int64_t j, int64_t) {
  return uint32_t(i + 3 * j);
}
inline std::array<float, 3> normal_of(int64_t i, int64_t j, int64_t k) {
  return {float(i) + 0.25f, -float(j), float(k) * 0.5f};
}
inline uint32_t geometry_of(int64_t, int64_t, int64_t k) {
  return uint32_t(k);
}
inline uint32_t primitive_of(int64_t i, int64_t j, int64_t) {
  return uint32_t(j * 1000 + i);
}

// Calls f(i, j, k) for the set voxels of `bricks` in the order attributes.h numbers them.
inline void for_each_set_voxel(const std::vector<Brick>& bricks,
                               const std::function<void(int64_t, int64_t, int64_t)>& f) {
  for (const Brick& b : bricks)
    for (int lz = 0; lz < 8; ++lz)
      for (int bit = 0; bit < 64; ++bit)
        if ((b.mask[size_t(lz)] >> bit) & 1)
          f(8 * b.coord.x + (bit & 7), 8 * b.coord.y + (bit >> 3), 8 * b.coord.z + lz);
}

// Fills each tile's TileAttributes with the values above for the attributes of `want`.
inline void fill_attributes(VoxelSet& set, const AttributeSet& want) {
  std::vector<TileBricks> tiles = set.tiles();
  VoxelSet out(set.grid());
  for (TileBricks& t : tiles) {
    TileAttributes& a = t.attributes;
    for_each_set_voxel(t.bricks, [&](int64_t i, int64_t j, int64_t k) {
      if (want.color) a.color.push_back(color_of(i, j, k));
      if (want.material) a.material.push_back(material_of(i, j, k));
      if (want.normal)
        for (float c : normal_of(i, j, k)) a.normal.push_back(c);
      if (want.primitive) {
        a.geometry.push_back(geometry_of(i, j, k));
        a.primitive.push_back(primitive_of(i, j, k));
      }
    });
    out.append(std::move(t));
  }
  set = std::move(out);
}

// A real one-bit result to hang attributes on: bunny00 at `resolution`, `tile`-voxel tiles.
inline VoxelSet bunny_voxels(int tile, int resolution) {
  const Mesh bunny = load_cgal_mesh("bunny00");
  VoxelizeOptions o;
  o.threads = 2;
  o.tile_size = tile;
  return voxelize({bunny}, grid_for(bunny, resolution), o);
}

}  // namespace topovox::test
