// The target catalogue as `topovox targets` prints it.
#include "topovox/targets.h"

namespace topovox {

const std::vector<TargetInfo>& target_catalogue() {
  static const std::vector<TargetInfo> catalogue = {
      {Target::kCrosshair, "crosshair", "6-separating, thin, 6-tunnel-free",
       "three segments joining opposite face centres", 6, 6},
      {Target::kDiagonals, "diagonals", "26-separating", "the four space diagonals", 26, 0},
      {Target::kEdges, "edges", "26-separating",
       "the twelve voxel edges (a hit on an edge marks the 4 voxels sharing it)", 26, 0},
      {Target::kSingleDiagonal, "single-diagonal", "6-separating, sparsest target",
       "one space diagonal, from the all-even corner to the all-odd corner (paper Fig. 14)", 6, 0},
      {Target::kTunnelFree18, "tunnel-free-18", "18-tunnel-free, 18-separating",
       "the centre joined to the 6 face centres and the 12 edge midpoints", 18, 18},
      {Target::kTunnelFree26, "tunnel-free-26", "26-tunnel-free, 26-separating",
       "the centre joined to the face centres, edge midpoints and the 8 corners", 26, 26},
      {Target::kFoam, "foam", "6-separating, irregular (seeded)",
       "a seeded random point inside joined to seeded random points on the faces (shared with "
       "the neighbour)",
       6, 0},
      {Target::kCover, "cover", "26-separating, conservative (the whole closed voxel)",
       "the whole closed voxel box (exact overlap; every other target's result is a subset)", 26,
       0},
      {Target::kCenter, "center", "solid: voxel centres inside (non-zero winding)",
       "the voxel centre (solids: inside by the winding number along the centre lines)", 6, 0},
      {Target::kSheets, "sheets", "curves: 26-connected",
       "the three squares bisecting the voxel (a curve's crossing of a mid-plane marks the voxel "
       "it lies in)",
       0, 0, 26},
      {Target::kFaces, "faces", "curves: 6-connected",
       "the voxel's boundary (a curve's crossing of a face marks both voxels, of an edge 4, of a "
       "corner 8)",
       0, 0, 6},
  };
  return catalogue;
}

const TargetInfo& target_info(Target target) {
  for (const TargetInfo& info : target_catalogue())
    if (info.target == target) return info;
  return target_catalogue().front();
}

std::optional<Target> parse_target(std::string_view name) {
  for (const TargetInfo& info : target_catalogue())
    if (info.name == name) return info.target;
  return std::nullopt;
}

}  // namespace topovox
