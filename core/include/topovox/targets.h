// The catalogue of intersection targets: the small shape inside each voxel that the geometry must
// meet for the voxel to be kept, and the topological guarantee that shape gives.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace topovox {

enum class Target {
  kCrosshair,       // three segments joining opposite face centres: 6-separating, thin
  kDiagonals,       // the four space diagonals: 26-separating
  kEdges,           // the twelve voxel edges: 26-separating
  kSingleDiagonal,  // one space diagonal, all-even to all-odd corner (paper Fig. 14): 6-separating
  kTunnelFree18,    // centre joined to face centres and edge midpoints: 18-tunnel-free
  kTunnelFree26,    // ... and to the corners: 26-tunnel-free (contains kDiagonals)
  // A seeded random point inside each voxel joined to a seeded random point on each of its six
  // faces; a face's point is shared with the neighbour across it, so the target stays connected
  // across faces: 6-separating, with an irregular pattern (paper section 6). Points are on a
  // 1/1024-voxel lattice, a function of (seed, voxel or face) only: the same whatever the
  // tiling, threads or machine. Cast as short rays per candidate voxel (Embree engine).
  kFoam,
  // The whole closed voxel box: kept iff it meets a primitive (quads as Embree's triangles
  // (v0,v1,v3) and (v2,v3,v1)), touching included, decided exactly. 26-separating and
  // conservative: every other target's result is a subset. Triangles and quads only; it has its
  // own engine (options.engine must be kAuto, options.rays kLong), and VoxelizeStats::engine_used
  // reports kAuto for it, since that engine is neither kEmbree nor kProjection.
  kCover,
  // A solid target: the voxel centre. Kept iff the centre is inside the geometry by the non-zero
  // winding rule along the z line through it (or the majority of the x, y and z windings, see
  // VoxelizeOptions::solid_vote), crossings counted from outside the scene and decided exactly
  // under the perturbation (a centre on a face belongs to the side the shifted input leaves it on;
  // a line through a shared mesh edge or vertex crosses exactly one of its triangles). Nested
  // shells of the same orientation stay inside; a shell of reversed orientation inside another
  // cancels it (a hollow). Triangles and quads; own engine (engine kAuto, rays kLong). Separation
  // 6 in check_separation's sense: on a closed mesh every untouched inside voxel is in the result,
  // so no free path starts inside (the result is not within the cover: check with --no-cover).
  kCenter,
  // Targets for effectively one-dimensional input (curves, as their centre lines; paper section
  // 3.1, Figs. 9c and 10). kSheets: the three squares bisecting the voxel (the mid-planes
  // x = i + 1/2 etc. inside it); a crossing of a mid-plane marks the voxel it lies in:
  // 26-connected. kFaces: the voxel's boundary; a crossing of an integer plane marks both voxels
  // of the face (of a lattice edge all 4, of a corner all 8): 6-connected. Curves only.
  kSheets,
  kFaces,
};

struct TargetInfo {
  Target target;
  std::string_view name;         // as on the command line: "crosshair", "single-diagonal"
  std::string_view guarantee;    // e.g. "6-separating, thin, 6-tunnel-free"
  std::string_view description;  // the shape in words
  int separation;                // k of the k-separation it guarantees for closed surfaces
  int tunnel_free;               // k of the k-tunnel-freeness it guarantees (0: none promised)
  int curve_connectivity = 0;    // 1D targets: k of the k-connectivity of a curve's voxels
};

// Whether the target is for one-dimensional input (curves): kSheets, kFaces.
inline bool is_curve_target(Target t) {
  return t == Target::kSheets || t == Target::kFaces;
}

const std::vector<TargetInfo>& target_catalogue();
const TargetInfo& target_info(Target target);
std::optional<Target> parse_target(std::string_view name);

}  // namespace topovox
