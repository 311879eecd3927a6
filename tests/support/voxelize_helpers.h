// voxelize for tests: the few options a test varies, named at the call site.
#pragma once

#include <vector>

#include "topovox/grid.h"
#include "topovox/scene.h"
#include "topovox/voxelize.h"

namespace topovox::test {

// The targets made of segments (no foam, cover, center or 1D targets), in their usual order.
inline constexpr Target kSegmentTargets[] = {Target::kCrosshair,    Target::kDiagonals,
                                             Target::kEdges,        Target::kSingleDiagonal,
                                             Target::kTunnelFree18, Target::kTunnelFree26};

// What tests vary in VoxelizeOptions; every other field keeps its default. Written with
// designated initializers: {.target = Target::kCenter, .threads = 1, .tile = 16}.
struct RunOptions {
  Target target = VoxelizeOptions{}.target;
  EngineKind engine = VoxelizeOptions{}.engine;
  RayMode rays = VoxelizeOptions{}.rays;
  int threads = VoxelizeOptions{}.threads;
  int tile = VoxelizeOptions{}.tile_size;
  bool fill = VoxelizeOptions{}.fill;
  bool solid_vote = VoxelizeOptions{}.solid_vote;
};

VoxelizeOptions voxelize_options(const RunOptions& run);

// voxelize with `run`'s options; throws as voxelize does.
VoxelSet voxelize_with(const std::vector<Mesh>& meshes, const Grid& grid, const RunOptions& run);
VoxelSet voxelize_with(const Scene& scene, const Grid& grid, const RunOptions& run);
// The common case: one target on one engine, the rest default.
VoxelSet voxelize_with(const std::vector<Mesh>& meshes, const Grid& grid, Target target,
                       EngineKind engine = EngineKind::kAuto);
VoxelSet voxelize_with(const Scene& scene, const Grid& grid, Target target,
                       EngineKind engine = EngineKind::kAuto);

// A scene of one part.
Scene scene_of(const Curves& curves);

}  // namespace topovox::test
