// voxelize for tests (see voxelize_helpers.h).
#include "support/voxelize_helpers.h"

namespace topovox::test {

VoxelizeOptions voxelize_options(const RunOptions& run) {
  VoxelizeOptions o;
  o.target = run.target;
  o.engine = run.engine;
  o.rays = run.rays;
  o.threads = run.threads;
  o.tile_size = run.tile;
  o.fill = run.fill;
  o.solid_vote = run.solid_vote;
  o.inside = run.inside;
  return o;
}

VoxelSet voxelize_with(const std::vector<Mesh>& meshes, const Grid& grid, const RunOptions& run) {
  return voxelize(meshes, grid, voxelize_options(run));
}

VoxelSet voxelize_with(const Scene& scene, const Grid& grid, const RunOptions& run) {
  return voxelize(scene, grid, voxelize_options(run));
}

VoxelSet voxelize_with(const std::vector<Mesh>& meshes, const Grid& grid, Target target,
                       EngineKind engine) {
  return voxelize_with(meshes, grid, {.target = target, .engine = engine});
}

VoxelSet voxelize_with(const Scene& scene, const Grid& grid, Target target, EngineKind engine) {
  return voxelize_with(scene, grid, {.target = target, .engine = engine});
}

Scene scene_of(const Curves& curves) {
  Scene s;
  s.curves.push_back(curves);
  return s;
}

}  // namespace topovox::test
