// voxelize for tests: the few options a test varies, named at the call site.
#pragma once

#include <algorithm>
#include <cstddef>
#include <initializer_list>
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
  InsideRule inside = VoxelizeOptions{}.inside;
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

// The values a slow property sweep runs over: all of them, or in the sanitizer build only the first
// `under_sanitizers`. That build is there to find memory errors and undefined behaviour, which the
// small cases reach through the same code; the Release build of the same test runs the whole
// sweep, so no property goes unchecked and CI's time goes to code that could be unsafe.
template <class T>
std::vector<T> sweep(std::initializer_list<T> values, size_t under_sanitizers) {
#ifdef TOPOVOX_SANITIZED
  return {values.begin(), values.begin() + std::min(under_sanitizers, values.size())};
#else
  (void)under_sanitizers;
  return values;
#endif
}
// Whether this is the sanitizer build (for a sweep that is not a list of values).
#ifdef TOPOVOX_SANITIZED
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif

// A sink that cancels its `token` at the first tile it receives and counts the tiles that still
// arrive (those already in flight); keeps nothing. Give the job `&sink.token` as its cancel.
struct CancelAtFirstTileSink final : VoxelSink {
  CancelToken token;
  size_t received = 0;
  void consume(TileBricks&&) override {
    ++received;
    token.cancel();
  }
  bool keeps_bricks() const override { return false; }
};

// A scene of one part.
Scene scene_of(const Curves& curves);

}  // namespace topovox::test
