// The voxel grid and lattice space. Voxel (i,j,k) is the closed box [i,i+1]x[j,j+1]x[k,k+1] in
// lattice space; world = origin + voxel_size * lattice.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "topovox/geometry.h"
#include "topovox/status.h"

namespace topovox {

// Largest grid dimension per axis. Voxel indices fit in int32 and linear brick keys in 64 bits.
inline constexpr int64_t kMaxGridDim = int64_t{1} << 20;

struct Grid {
  Vec3d origin;                   // world position of lattice point (0,0,0), the grid's min corner
  double voxel_size = 1;          // world units per voxel edge, > 0
  std::array<int64_t, 3> dims{};  // voxels per axis, each in [1, kMaxGridDim]

  Vec3d lattice_from_world(const Vec3d& p) const {
    return {(p.x - origin.x) / voxel_size, (p.y - origin.y) / voxel_size,
            (p.z - origin.z) / voxel_size};
  }
  Vec3d world_from_lattice(const Vec3d& p) const {
    return {origin.x + p.x * voxel_size, origin.y + p.y * voxel_size, origin.z + p.z * voxel_size};
  }
  uint64_t voxel_count() const { return uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]); }
};

// How the user asks for a grid. Exactly one of: resolution; voxel_size; voxel_size + origin + dims.
struct GridSpec {
  std::optional<int64_t> resolution;  // voxels spanning the longest side of the input bounds
  std::optional<double> voxel_size;   // world units per voxel
  std::optional<Vec3d> origin;        // explicit grid: min corner in world units
  std::optional<std::array<int64_t, 3>> dims;  // explicit grid: voxels per axis
  int64_t padding = 1;  // empty voxels added on every side (resolution/voxel_size)
};

// Checks a spec on its own (ranges, finiteness, a consistent combination of fields).
Status validate(const GridSpec& spec);

// Builds the grid for input bounds `bounds` (world units). With resolution or voxel size the
// bounds are centred in the grid and `padding` voxels are added per side. Errors (thrown as
// Error::kInvalidArgument, naming the field) for empty/non-finite bounds, a zero-extent input with
// only a resolution, or dims over kMaxGridDim; nothing is allocated.
Grid make_grid(const GridSpec& spec, const Box3d& bounds);

// Checks an explicit grid (finite origin, voxel size > 0, dims in [1, kMaxGridDim]).
Status validate(const Grid& grid);

}  // namespace topovox
