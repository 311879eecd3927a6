// `topovox voxelize --server A,B,C --shards K`: the grid split into K tile-aligned regions, sent to
// the servers concurrently, a failed region retried on another server, the regions merged into
// exactly the single-request result (tiles in the engine's order, so the files are identical).
#pragma once

#include <vector>

#include "cli_args.h"
#include "topovox/client/tls.h"
#include "topovox/geometry.h"
#include "topovox/scene.h"
#include "topovox/v1/voxelizer.pb.h"

namespace topovox::shard {

// A region of the grid: voxels lo <= v < hi.
struct Region {
  std::array<int64_t, 3> lo{}, hi{};
};

// Splits `dims` into at most `k` boxes of whole tiles along the axis with the most tiles (z first
// on ties); fewer when that axis has fewer than k tiles. Their union is the grid, they are
// disjoint, and every tile lies in exactly one of them.
std::vector<Region> split_grid(const std::array<int64_t, 3>& dims, int tile, int k);

// Runs `request` (grid, target, options; no scene) over args.servers in args.shards regions and
// writes args.outputs, over TLS when `tls` is enabled. Throws Error naming the server and region
// that failed everywhere.
int run_sharded(const cli::VoxelizeArgs& args, const Scene& scene,
                const v1::VoxelizeRequest& request, const client::TlsCredentials& tls);

// The summary's inside rule (Summary.inside_used; a value outside the enum is a malformed stream,
// kInternal), and the line the CLI prints on stderr for --inside auto (shared by the single-request
// run, remote.cpp, and the sharded one).
InsideRule inside_used(const v1::Summary& summary);
void report_inside(const cli::VoxelizeArgs& args, const v1::Summary& summary);

}  // namespace topovox::shard
