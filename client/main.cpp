// topovox: the command-line client. Runs the engine in-process: voxelize, verify, targets.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cli_args.h"
#include "inspect.h"
#include "load_input.h"
#include "progress.h"
#include "rasterize.h"
#include "remote.h"
#include "stats_json.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/scene_io.h"
#include "topovox/io/voxel_io.h"
#include "topovox/verify.h"
#include "topovox/version.h"
#include "topovox/voxelize.h"

namespace {

using namespace topovox;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage = R"(topovox: topological voxelization (Laine's intersection targets)

usage:
  topovox voxelize INPUT -o OUTPUT [-o OUTPUT ...] [grid] [options]
  topovox verify INPUT VOXELS [--target NAME] [--thin AXIS] [--connectivity K]
                 [--tunnel-free K] [--no-cover]
  topovox targets
  topovox inspect MESH [--json] [--examples N] [--threads N] [--memory-budget MIB]
                 [--max-tests N]
                 (why a mesh does or does not bound a solid: boundary, non-manifold and
                 inconsistently oriented edges, degenerate and duplicate faces, shells,
                 self-intersections; --max-tests caps the exact triangle-pair tests, 2^27)
  topovox health [--server HOST:PORT] [--service NAME] [--timeout S] [--tls-ca FILE ...] [--token-file FILE]
                 (default server: where topovox-server listens in this environment,
                 TOPOVOX_SERVER_PORT / TOPOVOX_SERVER_LISTEN, else 127.0.0.1:50051)
  topovox rasterize INPUT.svg|INPUT.json -o OUT.png|.tif|.exr|.txt --size W[xH] [--target NAME]
                 (2D paths; see `topovox rasterize --help`)
  topovox --help | --version

grid (one of; default --resolution 256):
  --resolution N            the longest side of the input's bounds spans N voxels
  --voxel-size S            voxels of S world units
  --origin X Y Z --dims NX NY NZ --voxel-size S   an explicit grid
  --padding P               empty voxels added per side (default 1; not for explicit grids)

options:
  --target NAME             crosshair (default), diagonals, edges, single-diagonal,
                            tunnel-free-18, tunnel-free-26, cover, center (solid: voxel
                            centres inside by non-zero winding; see `topovox targets`)
  --attributes LIST         what each voxel carries besides its bit, any of
                            color,material,normal,primitive (default none); written by
                            .vdb .vox .ply .ijk (.png shows colour; .binvox has none)
  --fill                    add the center target's inside voxels to the target's result
                            (e.g. --target crosshair --fill: a solid voxelization)
  --inside RULE             center/--fill: winding (default: non-zero winding along z,
                            exact for closed meshes, streaks at holes), vote (2 of the 3
                            axis windings non-zero), generalized (generalized winding
                            number >= 1/2: for open, broken and overlapping meshes),
                            auto (generalized when the meshes are open, else winding;
                            says which on stderr)
  --solid-vote              the same as --inside vote
  --engine E                auto (default: projection), embree, projection
  --rays long|short         embree: long lattice rays (default) or the paper's per-voxel
                            segments as short rays (short makes auto pick embree)
  --seed N                  the foam target's random points (default 1)
  --threads N               worker threads (default: all cores)
  --tile N                  tile edge in voxels, a multiple of 8 (default 128)
  --memory-budget MIB       refuse jobs that need more (default 8192)
  --preview-axis x|y|z      the .png outputs show one layer of voxels across this axis, in
                            their colours or material colours, instead of the 3D view
  --slice N                 with --preview-axis: the layer (default the middle one)
  --stats-json FILE         write timings and counts as JSON
  --sync                    fsync every output before renaming it into place (survives a
                            power loss; off by default: see topovox/io/output.h)
  --quiet                   no summary line
  --server HOST:PORT        run the engine on a topovox-server (same output files, byte for
                            byte); scenes over 1 MiB are uploaded once and then sent by id
  --upload                  with --server: always send the scene by id (UploadScene)
  --deadline S              with --server: give up after S seconds
  --stall-seconds S         with --server: give up on a server that sends nothing for S seconds
                            (default 60; with --shards its region is retried elsewhere)
  --server A,B,C --shards K split the grid into K regions sent to the servers concurrently
                            (a failed region is retried on another server); same output files
  --tls-ca FILE             with --server (and health): TLS, the server's certificate verified
                            against this CA (PEM); without it the connection is plaintext
  --tls-cert FILE --tls-key FILE
                            mutual TLS: the client's certificate and key (PEM)
  --tls-server-name NAME    TLS: check the certificate for NAME instead of the host of
                            HOST:PORT (a certificate issued to a service name, reached by IP)
  --token-file FILE         with --server (and health): the bearer token for a server that
                            requires one (the file holds the token itself); default: the
                            environment's TOPOVOX_TOKEN, else none

INPUT: a mesh file (anything Assimp reads; .off by topovox's own reader) or a .json scene of
meshes, instances and analytic primitives (sphere, ellipsoid, box, cylinder, cone, capsule,
torus; format in README.md)
outputs by extension: .binvox .vdb .vox .ply .ijk .png
verify reads .ijk or .binvox and checks the target's separation guarantee on a closed mesh,
that every voxel meets the surface, and optionally thinness, connectivity and k-tunnel-freeness
(--tunnel-free K: no segment between the centres of two k-neighbouring voxels outside the result
meets the surface; K is 6, 18 or 26).
exit status: 0 ok, 1 a verified property fails, 2 bad usage or input (an output path that cannot
be written too), 3 over a limit (also a full disk, quota or file size limit), 4 internal error
)";

int exit_code(StatusCode code) {
  switch (code) {
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 2;
    case StatusCode::kResourceExhausted:
    case StatusCode::kCancelled:
    case StatusCode::kDeadlineExceeded:
      return 3;
    default:
      return 4;
  }
}

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

using cli::ProgressBar;

// The attribute keys of the stats file, only for a run that asked for attributes (the one-bit
// run's file keeps its keys): the names, the bytes the attributes took, and the .vox palette.
void add_attribute_stats(cli::StatsJson& json, const AttributeSet& asked, const VoxelSet& voxels,
                         const std::optional<io::VoxelWriteReport>& palette) {
  if (!asked.any()) return;
  uint64_t bytes = 0;
  for (const TileBricks& tile : voxels.tiles()) bytes += tile.attributes.bytes();
  json["attributes"] = attributes_name(asked);
  json["attribute_bytes"] = bytes;
  json["attribute_bytes_per_voxel"] =
      voxels.voxel_count() ? double(bytes) / double(voxels.voxel_count()) : 0.0;
  if (palette) {
    json["palette_entries"] = palette->palette_entries;
    json["palette_mean_error"] = palette->palette_mean_error;
    json["palette_max_error"] = palette->palette_max_error;
  }
}

int run_voxelize(const std::vector<std::string>& argv) {
  const auto t0 = Clock::now();
  cli::VoxelizeArgs args = cli::parse_voxelize(argv);
  for (const std::string& out : args.outputs)
    if (!io::is_voxel_output(out))
      throw Error(StatusCode::kInvalidArgument,
                  "-o " + out + ": unknown output format (use .binvox .vdb .vox .ply .ijk .png)");
  cli::check_output_paths(args.outputs, args.stats_json);
  if (!args.server.empty()) return remote::run_voxelize(args);
  io::ImportStats import;
  io::SceneFileOptions file_options;
  const Scene scene =
      cli::load_input(args.input, args.options.attributes, args.options.memory_budget, args.quiet,
                      &import, &file_options);
  cli::apply_scene_options(args, file_options);
  const double load_s = since(t0);
  const Grid grid = make_grid(args.grid, scene_bounds(scene));

  ProgressBar bar(!args.quiet);
  args.options.progress = [&](double f) { bar.update(f); };
  VoxelizeStats stats;
  const VoxelSet voxels = voxelize(scene, grid, args.options, &stats);
  bar.finish();

  const auto tw = Clock::now();
  std::optional<io::VoxelWriteReport> palette;  // of the first .vox with a palette
  for (const std::string& out : args.outputs) {
    const io::VoxelWriteReport report = io::write_voxels(out, voxels, args.png, args.output);
    if (report.palette_entries && !palette) palette = report;
  }
  const double write_s = since(tw), total_s = since(t0);

  if (!args.quiet) {
    std::printf(
        "topovox: %llu voxels in %llu bricks, grid %lldx%lldx%lld, target %s, engine %s: "
        "%.3f s (%.1f M voxels/s); total %.3f s -> %s\n",
        static_cast<unsigned long long>(stats.voxels),
        static_cast<unsigned long long>(stats.bricks), static_cast<long long>(grid.dims[0]),
        static_cast<long long>(grid.dims[1]), static_cast<long long>(grid.dims[2]),
        std::string(target_info(args.options.target).name).c_str(), engine_name(stats.engine_used),
        stats.seconds, double(stats.voxels) / std::max(1e-9, stats.seconds) / 1e6, total_s,
        cli::joined(args.outputs).c_str());
  }
  const std::string choice =
      cli::inside_choice(args.options, stats.inside_used, stats.boundary_edges);
  if (!args.quiet && !choice.empty()) std::fprintf(stderr, "topovox: %s\n", choice.c_str());
  if (!args.quiet && !stats.dimensions.empty())
    std::printf("topovox: effective dimensions: %s\n", stats.dimensions.c_str());
  if (!args.quiet && palette)
    std::printf("topovox: .vox palette of %d colours, error in Oklab mean %.4f, max %.4f\n",
                palette->palette_entries, palette->palette_mean_error, palette->palette_max_error);
  if (!args.stats_json.empty()) {
    cli::StatsJson json = {{"input", args.input},
                           {"triangles", import.triangles},
                           {"target", std::string(target_info(args.options.target).name)},
                           {"engine", engine_name(stats.engine_used)},
                           {"dims", grid.dims},
                           {"voxel_size", grid.voxel_size},
                           {"voxels", stats.voxels},
                           {"bricks", stats.bricks},
                           {"tiles", stats.tiles},
                           {"rays", stats.rays},
                           {"hits", stats.hits},
                           {"load_seconds", load_s},
                           {"setup_seconds", stats.setup_seconds},
                           {"engine_seconds", stats.seconds},
                           {"write_seconds", write_s},
                           {"total_seconds", total_s},
                           {"peak_rss_mib", peak_rss_mib()}};
    cli::add_inside_stats(json, args.options, stats.inside_used, stats.boundary_edges);
    if (stats.inside_used == InsideRule::kGeneralized)
      json["winding_evaluations"] = stats.winding_evaluations;
    add_attribute_stats(json, args.options.attributes, voxels, palette);
    cli::write_stats_json(args.stats_json, json, args.output);
  }
  return 0;
}

int run_verify(const std::vector<std::string>& argv) {
  const cli::VerifyArgs args = cli::parse_verify(argv);
  const std::vector<Mesh> meshes = {io::load_mesh(args.input)};
  const VoxelSet voxels = io::read_voxels(args.voxels);
  const TargetInfo& info = target_info(args.target);
  bool ok = true;
  const SeparationReport sep = check_separation(meshes, voxels, info.separation);
  std::printf("%s-separating (target %s): %s  [inside %llu, outside %llu voxels]%s%s\n",
              std::to_string(info.separation).c_str(), std::string(info.name).c_str(),
              sep.separating ? "yes" : "NO", static_cast<unsigned long long>(sep.inside_voxels),
              static_cast<unsigned long long>(sep.outside_voxels), sep.message.empty() ? "" : " ",
              sep.message.c_str());
  ok = ok && sep.separating;
  if (args.cover) {
    const CoverReport cover = check_within_cover(meshes, voxels);
    std::printf("within the cover: %s", cover.stray_voxels == 0 ? "yes\n" : "NO");
    if (cover.stray_voxels)
      std::printf(" (%llu stray voxels, first at %lld %lld %lld)\n",
                  static_cast<unsigned long long>(cover.stray_voxels),
                  static_cast<long long>(cover.first_stray[0]),
                  static_cast<long long>(cover.first_stray[1]),
                  static_cast<long long>(cover.first_stray[2]));
    ok = ok && cover.stray_voxels == 0;
  }
  if (args.thin_axis) {
    const int64_t m = max_voxels_per_column(voxels, *args.thin_axis);
    std::printf("thin along %c: %s (at most %lld voxels per column)\n", "xyz"[*args.thin_axis],
                m <= 1 ? "yes" : "NO", static_cast<long long>(m));
    ok = ok && m <= 1;
  }
  if (args.connectivity) {
    const uint64_t n = connected_components(voxels, *args.connectivity);
    std::printf("%d-connected: %s (%llu components)\n", *args.connectivity, n == 1 ? "yes" : "NO",
                static_cast<unsigned long long>(n));
    ok = ok && n == 1;
  }
  if (args.tunnel_free) {
    const TunnelReport tunnel = check_tunnel_free(meshes, voxels, *args.tunnel_free);
    std::printf("%d-tunnel-free: %s (%s)\n", *args.tunnel_free, tunnel.tunnel_free ? "yes" : "NO",
                tunnel.message.c_str());
    ok = ok && tunnel.tunnel_free;
  }
  return ok ? 0 : 1;
}

int run_targets() {
  std::printf("%-16s %-36s %s\n", "target", "guarantee", "shape");
  for (const TargetInfo& t : target_catalogue())
    std::printf("%-16s %-36s %s\n", std::string(t.name).c_str(), std::string(t.guarantee).c_str(),
                std::string(t.description).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(kUsage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::printf("topovox %s\n", kVersion);
    return 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "voxelize") return run_voxelize(args);
    if (cmd == "verify") return run_verify(args);
    if (cmd == "targets") return run_targets();
    if (cmd == "inspect") return cli::run_inspect(args);
    if (cmd == "health") return remote::run_health(args);
    if (cmd == "rasterize") return cli::run_rasterize(args);
    std::fprintf(stderr, "topovox: unknown command '%s' (see `topovox --help`)\n", cmd.c_str());
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "topovox %s: error: %s\n", cmd.c_str(), e.what());
    return exit_code(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "topovox %s: error: out of memory\n", cmd.c_str());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox %s: internal error: %s\n", cmd.c_str(), e.what());
    return 4;
  }
}
