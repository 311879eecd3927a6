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
