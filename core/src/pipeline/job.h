// A voxelize job as the pipeline runs it: one or two passes (parts of the scene, each with the
// options it is voxelized with) checked against their targets, their engines chosen, the job's
// fixed cost refused before anything large is allocated, then one tile stream into the sink.
#pragma once

#include <vector>

#include "pipeline/lattice.h"
#include "topovox/grid.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// One pass of a job: a part of the scene and the options it is voxelized with (the caller's, or
// for the 1D part of a mixed-dimension scene, its 1D target's).
struct Pass {
  ScenePart part;
  VoxelizeOptions options;
};

// Voxelizes the passes (at most kMaxPasses) into one result, streamed to the sink tile by tile in
// z-y-x order as tiles finish: each tile holds the union of every pass's voxels, computed once on
// one tile grid (the surface engine, the 1D engine and the solid pass, as they apply). `job`
// holds the settings of the job as a whole (threads, tile size, memory budget, max_bricks,
// region, cancel, progress); the passes' own options choose what each pass voxelizes. Throws
// Error as voxelize() does.
VoxelizeStats run_job(const std::vector<Pass>& passes, const Grid& grid, const VoxelizeOptions& job,
                      VoxelSink& sink);

}  // namespace topovox::detail
