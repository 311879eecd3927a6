// Independent checks of a voxelization against its target's promise: k-separation for closed
// meshes (the paper's definition), no stray voxels outside the cover, thinness, connectivity.
// Nothing here shares code with the engine; it decides with exact predicates and dense bitmaps.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox {

struct SeparationReport {
  bool separating = false;
  int k = 6;
  uint64_t inside_voxels = 0;   // |I^d|: untouched voxels whose centre is inside
  uint64_t outside_voxels = 0;  // |O^d| within the checked box (the box is the grid + 1 layer)
  // When not separating: a free (non-result) voxel of I^d reached from O^d by a k-path.
  std::array<int64_t, 3> leak{};
  std::string message;
};

// Decides whether `result` is k-separating (k = 6 or 26) for the closed meshes: no k-connected
// path of non-result voxels from a voxel wholly inside to one wholly outside. "Wholly" is exact:
// no triangle meets the closed voxel box (exact overlap test, inclusive), and the centre's inside
// status comes from crossing parity along z with simulation-of-simplicity ties. Dense in the grid:
// refuses (kResourceExhausted) grids over `max_voxels`.
SeparationReport check_separation(const std::vector<Mesh>& closed_meshes, const VoxelSet& result,
                                  int k, uint64_t max_voxels = uint64_t{1} << 30);

struct CoverReport {
  uint64_t stray_voxels = 0;  // result voxels whose closed box meets no primitive
  std::array<int64_t, 3> first_stray{};
};
// Every result voxel must meet the surface (the cover is the conservative superset).
CoverReport check_within_cover(const std::vector<Mesh>& meshes, const VoxelSet& result);

// Thinness along `axis` (0, 1, 2): the largest number of result voxels in one column along axis.
// A thin voxelization of a surface whose normal is dominated by `axis` has 1.
int64_t max_voxels_per_column(const VoxelSet& result, int axis);

// Number of k-connected components (k = 6, 18 or 26) of the voxel set.
uint64_t connected_components(const VoxelSet& result, int k);

}  // namespace topovox
