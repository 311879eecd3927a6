// `topovox voxelize --server` and `topovox health`: gRPC calls to topovox-server, chunks decoded
// into the local VoxelSet, the same writers as a local run.
#include "remote.h"

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "grpc/health/v1/health.grpc.pb.h"
#include "load_input.h"
#include "progress.h"
#include "shard.h"
#include "stats_json.h"
#include "topovox/client/rpc.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/scene_io.h"
#include "topovox/io/voxel_io.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/job.h"
#include "topovox/wire/raster.h"
#include "topovox/wire/scene.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox::remote {

using cli::ProgressBar;

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The CLI's error for a failed call: the core code and what the gRPC code means to a client
// (with a hint when the transport's security is the likely cause).
Error remote_error(const std::string& server, const grpc::Status& s,
                   const client::TlsCredentials& tls) {
  return Error(wire::from_grpc(s.error_code()), "--server " + server + ": " +
                                                    wire::grpc_code_meaning(s.error_code()) + ": " +
                                                    client::explain_transport(s, tls));
}

// A channel to `server`: TLS when `tls` is enabled, else plaintext.
std::shared_ptr<grpc::Channel> open_channel(const std::string& server,
                                            const client::TlsCredentials& tls) {
  client::ChannelOptions options;
  options.tls = tls;
  return client::open_channel(server, options);
}

// The files of the --tls-* flags and the bearer token (--token-file or TOPOVOX_TOKEN) read
// (errors name the flag and the file).
client::TlsCredentials load_tls(const cli::TlsArgs& a) {
  return client::load_credentials(a.ca, a.cert, a.key, a.server_name, a.token_file);
}

Error malformed(const Status& s) {
  return Error(StatusCode::kInternal, "the server's stream is malformed: " + s.message());
}

void print_summary(const cli::VoxelizeArgs& args, const v1::VoxelizeRequest& request,
                   const Grid& grid, const v1::Summary& s, const std::string& how, double total_s) {
  std::printf(
      "topovox: %llu voxels in %llu bricks, grid %lldx%lldx%lld, target %s, engine %s on %s "
      "(scene %s): %.3f s on the server; total %.3f s -> %s\n",
      static_cast<unsigned long long>(s.voxels()), static_cast<unsigned long long>(s.bricks()),
      static_cast<long long>(grid.dims[0]), static_cast<long long>(grid.dims[1]),
      static_cast<long long>(grid.dims[2]), request.target().c_str(), s.engine_used().c_str(),
      args.server.c_str(), how.c_str(), s.total_seconds(), total_s,
      cli::joined(args.outputs).c_str());
}

}  // namespace

int run_voxelize(const cli::VoxelizeArgs& given) {
  const auto t0 = Clock::now();
  cli::VoxelizeArgs args = given;
  const client::TlsCredentials tls = load_tls(args.tls);
  // The same loading as the local run (main.cpp): a .json scene with every kind, else one mesh,
  // and the scene's options under the command line's.
  io::SceneFileOptions file_options;
  const Scene local =
      cli::load_input(args.input, args.options.attributes, args.options.memory_budget, args.quiet,
                      nullptr, &file_options);
  cli::apply_scene_options(args, file_options);

  wire::RequestAsks asks;
  if (args.memory_budget_set) asks.memory_budget_mib = args.memory_budget_mib;
  v1::VoxelizeRequest request = wire::request_to_proto(args.grid, args.options, asks);
  if (args.servers.size() > 1 || args.shards > 1)
    return shard::run_sharded(args, local, request, tls);

  auto stub = v1::Voxelizer::NewStub(open_channel(args.server, tls));
  // By id, the server may have the scene already (same content, same hash); it is uploaded if not.
  // Textures travel only when colour is asked for (the server then decodes them).
  const client::SceneSource source(wire::to_proto(local, args.options.attributes.color),
                                   args.upload);
  source.attach(&request);
  ProgressBar bar(!args.quiet);
  wire::VoxelizeStreamReader stream([&](double f) { bar.update(f); });
  stream.expect_attributes(args.options.attributes);
  bool uploaded = false;
  const grpc::Status status = client::voxelize(*stub, request, source.bytes, args.deadline_seconds,
                                               stream, &uploaded, args.stall_seconds);
  if (!stream.error().ok() || (status.ok() && !stream.finish().ok()))
    throw malformed(stream.error());
  bar.finish();
  if (!status.ok()) throw remote_error(args.server, status, tls);
  const std::string how = !source.by_id ? "inline" : uploaded ? "uploaded" : "cached";

  const VoxelSet voxels = stream.take_voxels();
  for (const std::string& out : args.outputs) io::write_voxels(out, voxels, args.png, args.output);
  const double total_s = since(t0);
  const Grid& grid = voxels.grid();
  const v1::Summary& s = stream.summary();
  if (!args.quiet) print_summary(args, request, grid, s, how, total_s);
  shard::report_inside(args, s);
  if (!args.stats_json.empty()) {
    cli::StatsJson json = {{"input", args.input},
                           {"server", args.server},
                           {"scene", how},
                           {"target", request.target()},
                           {"engine", s.engine_used()},
                           {"dims", grid.dims},
                           {"voxel_size", grid.voxel_size},
                           {"voxels", s.voxels()},
                           {"bricks", s.bricks()},
                           {"tiles", s.tiles()},
                           {"chunks", s.chunks()},
                           {"queue_seconds", s.queue_seconds()},
                           {"setup_seconds", s.setup_seconds()},
                           {"engine_seconds", s.engine_seconds()},
                           {"server_seconds", s.total_seconds()},
                           {"total_seconds", since(t0)}};
    cli::add_inside_stats(json, args.options, shard::inside_used(s), s.boundary_edges());
    cli::write_stats_json(args.stats_json, json, args.output);
  }
  return 0;
}

raster2d::RasterResult rasterize(const std::string& server, const cli::TlsArgs& tls_args,
                                 const raster2d::RasterInput& input,
                                 const raster2d::RasterOptions& options, double deadline_seconds) {
  const client::TlsCredentials tls = load_tls(tls_args);
  v1::RasterizeRequest request = wire::raster_to_proto(input);
  request.set_target(std::string(raster2d::target2d_info(options.target).name));
  request.mutable_options()->set_seed(options.foam_seed);
  request.mutable_options()->set_path_index(options.path_index);
  auto stub = v1::Voxelizer::NewStub(open_channel(server, tls));
  grpc::ClientContext ctx;
  client::set_deadline(ctx, deadline_seconds);
  wire::RasterizeStreamReader stream(request);
  const grpc::Status s = client::read_rasterize(*stub, ctx, request, stream);
  if (!s.ok()) throw remote_error(server, s, tls);
  if (Status bad = stream.finish(); !bad.ok())
    throw Error(StatusCode::kInternal,
                "--server " + server + ": the server's stream is malformed: " + bad.message());
  return stream.take_result();
}

std::string default_server_address() {
  if (const char* port = std::getenv("TOPOVOX_SERVER_PORT"); port && *port)
    return std::string("127.0.0.1:") + port;
  const char* listen = std::getenv("TOPOVOX_SERVER_LISTEN");
  if (!listen || !*listen) return "127.0.0.1:50051";
  const std::string address = listen;
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) return address;
  const std::string host = address.substr(0, colon), port = address.substr(colon);
  if (host.empty() || host == "0.0.0.0") return "127.0.0.1" + port;
  if (host == "[::]" || host == "[::0]") return "[::1]" + port;
  return address;
}

int run_health(const std::vector<std::string>& argv) {
  std::string server, service_name;
  cli::TlsArgs tls_args;
  double timeout = 5;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= argv.size()) throw Error(StatusCode::kInvalidArgument, a + ": needs a value");
      return argv[++i];
    };
    if (cli::tls_flag(a, value, tls_args)) continue;
    if (a == "--server")
      server = value();
    else if (a == "--service")
      service_name = value();
    else if (a == "--timeout")
      timeout = cli::parse_double(a, value());
    else
      throw Error(StatusCode::kInvalidArgument, "health: unexpected argument '" + a + "'");
  }
  if (server.empty()) server = default_server_address();
  const client::TlsCredentials tls = load_tls(tls_args);
  auto stub = grpc::health::v1::Health::NewStub(open_channel(server, tls));
  grpc::ClientContext ctx;
  client::set_deadline(ctx, timeout);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service_name);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status s = stub->Check(&ctx, req, &resp);
  if (!s.ok()) throw remote_error(server, s, tls);
  const bool serving = resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  std::printf("%s: %s\n", server.c_str(),
              grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status()).c_str());
  return serving ? 0 : 1;
}

}  // namespace topovox::remote
