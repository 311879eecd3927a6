// Internals shared by the voxel writers: brick/voxel iteration, and one writer per format, each
// writing into an OutputFile (output_file.h).
#pragma once

#include <bit>
#include <string>
#include <vector>

#include "output_file.h"
#include "topovox/io/voxel_io.h"
#include "topovox/voxel_set.h"

namespace topovox::io::detail {

// Visits every brick in the VoxelSet's iteration order (tiles in order, bricks in tile order).
template <class F>
void for_each_brick(const VoxelSet& set, F&& f) {
  for (const TileBricks& tile : set.tiles())
    for (const Brick& brick : tile.bricks) f(brick);
}

// Visits the voxels of one brick in VoxelSet::for_each_voxel's order (z, then y, then x), without
// the std::function call per voxel.
template <class F>
void for_each_voxel_of(const Brick& brick, F&& f) {
  const int64_t bx = int64_t{brick.coord.x} * kBrickSize;
  const int64_t by = int64_t{brick.coord.y} * kBrickSize;
  const int64_t bz = int64_t{brick.coord.z} * kBrickSize;
  for (int lz = 0; lz < kBrickSize; ++lz) {
    uint64_t word = brick.mask[size_t(lz)];
    while (word) {
      const int bit = std::countr_zero(word);
      word &= word - 1;
      f(bx + (bit & 7), by + (bit >> 3), bz + lz);
    }
  }
}

// The bricks of `set` in BrickCoord order (z, then y, then x), as pointers into the set: no copy of
// the bricks. The tiles of one tile layer (equal tile z, the engine's order) are merged by brick
// coordinate, their bricks being sorted within each tile; a set laid out otherwise is sorted
// whole. Throws Error(kInvalidArgument, "<path>: ...") for a brick coordinate that occurs twice (a
// VoxelSet holds each at most once; writing it would list voxels twice).
std::vector<const Brick*> bricks_in_order(const VoxelSet& set, const std::string& path);

// Visits the voxels of `bricks` (from bricks_in_order) in the canonical order of the voxel files:
// sorted by k, then j, then i, whatever the tiling that produced them. f(i0, j, k, bits) gets one
// row of 8 voxels along x at a time: voxel (i0 + b, j, k) for each bit b set in `bits` (never 0).
template <class F>
void for_each_voxel_row_in_order(const std::vector<const Brick*>& bricks, F&& f) {
  std::vector<size_t> rows;  // starts of the runs of equal brick y in one slab of equal brick z
  for (size_t slab = 0; slab < bricks.size();) {
    const int32_t bz = bricks[slab]->coord.z;
    rows.clear();
    size_t end = slab;
    for (; end < bricks.size() && bricks[end]->coord.z == bz; ++end)
      if (end == slab || bricks[end]->coord.y != bricks[end - 1]->coord.y) rows.push_back(end);
    rows.push_back(end);
    for (int lz = 0; lz < kBrickSize; ++lz) {
      const int64_t k = int64_t{bz} * kBrickSize + lz;
      for (size_t r = 0; r + 1 < rows.size(); ++r) {
        const int64_t j0 = int64_t{bricks[rows[r]]->coord.y} * kBrickSize;
        for (int ly = 0; ly < kBrickSize; ++ly)
          for (size_t b = rows[r]; b < rows[r + 1]; ++b)
            if (const auto bits = uint8_t(bricks[b]->mask[size_t(lz)] >> (8 * ly)))
              f(int64_t{bricks[b]->coord.x} * kBrickSize, j0 + ly, k, bits);
      }
    }
    slab = end;
  }
}

// The format writers. Each writes `voxels` (whose grid is valid and holds every voxel) into `out`,
// naming out.path() in its errors; write_voxels creates `out` and closes it. .vdb and .png are in
// modules (modules.cpp), which write through the FileSink interface.
void write_ijk(OutputFile& out, const VoxelSet& voxels);
void write_ply(OutputFile& out, const VoxelSet& voxels);
void write_binvox(OutputFile& out, const VoxelSet& voxels);
void write_vox(OutputFile& out, const VoxelSet& voxels);
void write_vdb(FileSink& out, const VoxelSet& voxels);
void write_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options);

// Lower-case extension of the file name in `path`, with the dot ("" if none).
std::string lower_extension(const std::string& path);

}  // namespace topovox::io::detail
