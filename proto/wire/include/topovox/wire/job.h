// The job gate of topovox.v1: a VoxelizeRequest's grid, target and options to core types (the
// server's side), and a grid spec and options to a request (the client's side). No gRPC calls.
#pragma once

#include <cstdint>
#include <optional>

#include "topovox/geometry.h"
#include "topovox/grid.h"
#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"
#include "topovox/voxelize.h"

namespace topovox::wire {

// What a VoxelizeRequest asks for, past the gate.
struct JobSpec {
  Grid grid;
  VoxelRegion region;  // options.region, or the whole grid when the request names none
  VoxelizeOptions options;
  uint32_t max_chunk_bytes = 0;  // 0: the server's default
};

// Limits a request is checked against (the server's configuration).
struct RequestLimits {
  int64_t max_grid_dim = kMaxGridDim;
  uint64_t max_bricks = uint64_t{1} << 32;
  uint64_t memory_budget = uint64_t{8} << 30;  // bytes per job
  int engine_threads = 0;
};

// Converts the grid, target and options of `request` for the scene bounds `bounds`.
// kInvalidArgument naming the field, or kResourceExhausted for a grid or budget over `limits`.
Status job_from_proto(const v1::VoxelizeRequest& request, const Box3d& bounds,
                      const RequestLimits& limits, JobSpec* out);

// What a client may ask beyond the grid and the options; 0 leaves the server's own value.
struct RequestAsks {
  uint64_t memory_budget_mib = 0;  // at most the server's per-job budget
  uint32_t max_chunk_bytes = 0;
};

// The inverse of job_from_proto: a request (without its scene) for `grid` and `options`: the
// target by name, engine, rays, fill, solid vote, seed, tile size, attributes and
// options.region; the
// thread count, cancel token, progress callback, memory budget and brick limit of `options` are
// the server's business and not sent (`asks` says what the client asks of those instead).
v1::VoxelizeRequest request_to_proto(const GridSpec& grid, const VoxelizeOptions& options,
                                     const RequestAsks& asks = {});

v1::Grid grid_to_proto(const Grid& grid);
// kInvalidArgument (naming the field) unless `message` is a usable grid.
Status grid_from_proto(const v1::Grid& message, Grid* out);
v1::VoxelBox region_to_proto(const VoxelRegion& region);
// The inside rules on the wire (Summary.inside_used, VoxelizeOptions.inside); nullopt for a value
// outside the enum.
v1::Inside inside_to_proto(InsideRule rule);
std::optional<InsideRule> inside_from_proto(v1::Inside rule);

}  // namespace topovox::wire
