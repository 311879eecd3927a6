// The remote side of the topovox CLI: `topovox voxelize ... --server HOST:PORT`,
// `topovox rasterize ... --server HOST:PORT` and `topovox health --server HOST:PORT`. The engine
// runs on a topovox-server; the result is decoded into the same VoxelSet (or RasterResult) the
// local engine makes, attributes (args.options.attributes) included, and written with the same
// writers.
#pragma once

#include <string>
#include <vector>

#include "cli_args.h"
#include "topovox/raster2d.h"

namespace topovox::remote {

// Voxelizes args.input on args.server and writes args.outputs (atomically, after the summary;
// the caller has checked their formats). Scenes over client::kInlineSceneLimit (1 MiB), or any
// with args.upload, go by id: the client first asks for the scene's content hash and uploads it
// (in 1 MiB pieces) only if the server does not have it.
// Throws Error with the server's status turned into a clear message.
int run_voxelize(const cli::VoxelizeArgs& args);

// `topovox rasterize ... --server HOST:PORT`: rasterizes `input` with `options` (target, seed,
// path index; threads are the server's) through the Rasterize RPC and returns the result as the
// local rasterize() would (pixels, path indices, segment and crossing counts). The stream is
// checked (pixels inside the image, sizes consistent). Throws Error with the server's status.
// TLS as `tls` says (plaintext when no --tls-ca).
raster2d::RasterResult rasterize(const std::string& server, const cli::TlsArgs& tls,
                                 const raster2d::RasterInput& input,
                                 const raster2d::RasterOptions& options, double deadline_seconds);

// `topovox health [--server HOST:PORT] [--service NAME] [--timeout S] [--tls-*]`: prints SERVING
// or NOT_SERVING; exit 0 only when serving. Without --server: the address topovox-server listens
// on in this environment (default_server_address).
int run_health(const std::vector<std::string>& argv);

// Where a topovox-server started in this environment without --listen/--port listens, as a
// client reaches it: TOPOVOX_SERVER_PORT=N (127.0.0.1:N), else TOPOVOX_SERVER_LISTEN (a wildcard
// host 0.0.0.0, :: or empty becomes the loopback address), else the server's default
// 127.0.0.1:50051. The server reads the same variables, PORT over LISTEN.
std::string default_server_address();
}  // namespace topovox::remote
