// Independent checks of a voxelization against its target's promise: k-separation for closed
// meshes (the paper's definition), k-tunnel-freeness, no stray voxels outside the cover, thinness,
// connectivity. Nothing here shares code with the engine; it decides with exact predicates.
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

// Decides whether `result` is k-separating (k = 6, 18 or 26) for the closed meshes: no k-connected
// path of non-result voxels from a voxel wholly inside to one wholly outside. "Wholly" is exact:
// no triangle meets the closed voxel box (exact overlap test, inclusive), and the centre's inside
// status comes from crossing parity along z with simulation-of-simplicity ties. The checked box is
// the grid plus one voxel layer on every side. With I^d or O^d empty the answer is separating and
// the message says there was nothing to separate. Dense in the grid: about 4 bits per voxel of the
// checked box; refuses (kResourceExhausted) boxes over `max_voxels` before allocating. Meshes are
// validated (kInvalidArgument); several meshes combine by the even-odd rule. Thread-safe.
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

struct TunnelReport {
  bool tunnel_free = false;
  int k = 6;
  uint64_t segments_checked = 0;  // candidate (triangle, voxel pair) segment tests
  // When not tunnel-free: the first pair found (triangles in order, then voxels z-y-x within the
  // triangle's range, then offsets), neither in the result; b - a is the k-neighbour offset.
  std::array<int64_t, 3> a{}, b{};
  std::string message;
};

// Decides whether `result` is k-tunnel-free (k = 6, 18 or 26) for the surface of `meshes`
// (Cohen-Or and Kaufman, as in the paper's section 5.2.2): no segment joining the centres of two
// k-neighbouring voxels, both outside the result, meets the surface. The surface need not be
// closed; quads are split along their 0-2 diagonal. Only pairs of voxels of result.grid() are
// considered (the result cannot hold others). The segment/triangle test is exact for the closed
// segment and the closed triangle (orientation predicates; zero-area triangles are segments or
// points), so a tunnel is reported only if the segment really meets the surface, including a
// touch at a single point.
// Work: for every triangle, the voxel centres in its bounding box grown by one voxel, times half
// the k-neighbourhood; over 2^31 such checks in total -> Error(kResourceExhausted) before any
// of them is done. Memory: a hash map of the result's bricks (sparse, never dense in the grid).
// Meshes are validated (kInvalidArgument), and so is k. Thread-safe; single-threaded.
TunnelReport check_tunnel_free(const std::vector<Mesh>& meshes, const VoxelSet& result, int k);

// The exact per-voxel classification that check_separation decides with, exposed so that tests and
// tools can look at single voxels. kTouched: some primitive meets the closed voxel box (the overlap
// test errs toward touched by ~1e-12 relative); kInside / kOutside: untouched, and the centre's
// z-line crosses the meshes an odd / even number of times below it (simulation of simplicity).
enum class VoxelClass : uint8_t { kTouched = 0, kInside = 1, kOutside = 2 };

struct VoxelClassification {
  std::array<int64_t, 3> lo{};      // lattice index of the first voxel of the box
  std::array<int64_t, 3> size{};    // voxels per axis
  std::vector<VoxelClass> classes;  // voxel lo + (x, y, z) at x + size[0] * (y + size[1] * z)
  VoxelClass at(int64_t i, int64_t j, int64_t k) const {
    return classes[size_t((i - lo[0]) + size[0] * ((j - lo[1]) + size[1] * (k - lo[2])))];
  }
};

// Classifies the voxel box [lo, lo + size) of `grid`'s lattice (it may reach outside the grid).
// One byte per voxel plus two bits during the work; refuses (kResourceExhausted) boxes over
// `max_voxels` before allocating. Meshes must be closed for kInside to mean anything.
VoxelClassification classify_voxels(const std::vector<Mesh>& closed_meshes, const Grid& grid,
                                    const std::array<int64_t, 3>& lo,
                                    const std::array<int64_t, 3>& size,
                                    uint64_t max_voxels = uint64_t{1} << 30);

// The exact predicates the judge decides with, exposed for their own tests. Exact for all finite
// inputs below 2^60 in magnitude (a double filter, then binary128 or expansion arithmetic).
namespace verify_detail {
// Sign of (b - a) x (c - a): +1 when a, b, c turn counterclockwise in the xy plane.
int orient2d(double ax, double ay, double bx, double by, double cx, double cy);
// Sign of (p - a) . ((b - a) x (c - a)).
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p);
// Whether the closed triangle meets the closed voxel box [i,i+1]x[j,j+1]x[k,k+1] (lattice space);
// errs toward true within ~1e-12 of the triangle's coordinate magnitude.
bool triangle_meets_voxel(const std::array<Vec3d, 3>& triangle, int64_t i, int64_t j, int64_t k);
}  // namespace verify_detail

}  // namespace topovox
