// topovox_openvdb_baseline: OpenVDB's meshToVolume (unsigned distance, half-width sqrt(3)/2
// voxel) on topovox's grid for --resolution N, timed and reported as JSON like `topovox voxelize`.
#include <sys/resource.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/MeshToVolume.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "topovox/grid.h"
#include "topovox/io/mesh_io.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: topovox_openvdb_baseline MESH --resolution N [--threads T] [--json FILE] "
    "[-o OUT.vdb] [--quiet]\n"
    "  runs openvdb::tools::meshToVolume<FloatGrid> (unsigned distance field, exterior and\n"
    "  interior half-width sqrt(3)/2 voxel) on topovox's grid for --resolution N\n"
    "  (T defaults to 2)\n";

struct BaselineArgs {
  std::string mesh;
  int64_t resolution = 0;
  int threads = 2;
  std::string json;
  std::string output;  // optional .vdb of the distance grid, so the whole run matches topovox's
  bool quiet = false;
};

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;  // Linux reports KiB
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "topovox_openvdb_baseline: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

int64_t parse_int(const std::string& flag, const std::string& text, int64_t lo, int64_t hi) {
  int64_t v = 0;
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end || v < lo || v > hi)
    usage_error(flag + ": '" + text + "' is not an integer in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  return v;
}

BaselineArgs parse_args(int argc, char** argv) {
  BaselineArgs out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--resolution" || a == "-r") {
      out.resolution = parse_int(a, value(), 1, topovox::kMaxGridDim - 2);
    } else if (a == "--threads" || a == "-j") {
      out.threads = int(parse_int(a, value(), 1, 1024));
    } else if (a == "--json") {
      out.json = value();
    } else if (a == "-o" || a == "--output") {
      out.output = value();
    } else if (a == "--quiet" || a == "-q") {
      out.quiet = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (out.mesh.empty()) {
      out.mesh = a;
    } else {
      usage_error("unexpected argument '" + a + "': give one mesh");
    }
  }
  if (out.mesh.empty()) usage_error("a mesh file is required");
  if (out.resolution == 0) usage_error("--resolution N is required");
  return out;
}

int run(const BaselineArgs& args) {
  const auto t0 = Clock::now();
  openvdb::initialize();
  topovox::io::ImportStats import;
  const topovox::Mesh mesh = topovox::io::load_mesh(args.mesh, &import);
  const double load_s = since(t0);

  // Exactly topovox's grid (voxel size = longest side / N, bounds centred, 1 voxel padding), and
  // index (0,0,0) of OpenVDB at the centre of topovox voxel (0,0,0): OpenVDB samples distances at
  // voxel centres, topovox's voxels are the closed unit boxes [i, i+1].
  topovox::GridSpec spec;
  spec.resolution = args.resolution;
  const topovox::Grid grid = topovox::make_grid(spec, topovox::referenced_bounds(mesh));
  const double vs = grid.voxel_size;
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(vs);
  xform->postTranslate(
      openvdb::Vec3d(grid.origin.x + 0.5 * vs, grid.origin.y + 0.5 * vs, grid.origin.z + 0.5 * vs));

  // The mesh adapter reads index-space points (MeshToVolume.h), so transform them first; quads
  // (none from load_mesh today) are split along their 0-2 diagonal as topovox's engines do.
  const auto ts = Clock::now();
  std::vector<openvdb::Vec3s> points(mesh.vertex_count());
  for (size_t i = 0; i < points.size(); ++i)
    points[i] = openvdb::Vec3s(xform->worldToIndex(openvdb::Vec3d(
        mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2])));
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(mesh.triangle_count() + 2 * mesh.quad_count());
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    triangles.emplace_back(mesh.triangles[3 * t], mesh.triangles[3 * t + 1],
                           mesh.triangles[3 * t + 2]);
  for (size_t q = 0; q < mesh.quad_count(); ++q) {
    const uint32_t* v = &mesh.quads[4 * q];
    triangles.emplace_back(v[0], v[1], v[2]);
    triangles.emplace_back(v[0], v[2], v[3]);
  }
  const openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(
      points, triangles);
  const double setup_s = since(ts);

  // Half the voxel diagonal: every voxel the surface meets has its centre that close to it, so the
  // band holds all of them (a superset of any topovox target) and some the surface only passes.
  const float half_width = float(std::sqrt(3.0) / 2.0);
  openvdb::FloatGrid::Ptr volume;
  double engine_s = 0;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(args.threads));
    tbb::task_arena arena(args.threads);
    arena.execute([&] {
      const auto te = Clock::now();
      volume = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
          adapter, *xform, half_width, half_width, openvdb::tools::UNSIGNED_DISTANCE_FIELD);
      engine_s = since(te);
    });
  }
  const uint64_t voxels = volume->activeVoxelCount();
  const uint64_t leaves = volume->tree().leafCount();
  // The band as delivered, in voxels (outside the timing): should not exceed half_width.
  double max_distance_voxels = 0;
  if (voxels > 0) max_distance_voxels = double(openvdb::tools::minMax(volume->tree()).max()) / vs;

  const auto tw = Clock::now();
  if (!args.output.empty()) {
    volume->setName("distance");
    openvdb::io::File file(args.output);
    file.write(openvdb::GridCPtrVec{volume});
    file.close();
  }
  const double write_s = since(tw), total_s = since(t0);

  if (!args.quiet)
    std::printf(
        "openvdb meshToVolume: %llu voxels in %llu leaves, voxel size %.6g, %d threads: %.3f s "
        "(%.1f M voxels/s); total %.3f s\n",
        static_cast<unsigned long long>(voxels), static_cast<unsigned long long>(leaves), vs,
        args.threads, engine_s, double(voxels) / std::max(1e-9, engine_s) / 1e6, total_s);
  if (!args.json.empty()) {
    std::ofstream js(args.json);
    char buf[1024];
    std::snprintf(
        buf, sizeof buf,
        "{\"input\": \"%s\", \"triangles\": %zu, \"target\": \"udf-halfdiag\", "
        "\"engine\": \"openvdb\", \"threads\": %d, \"dims\": [%lld, %lld, %lld], "
        "\"voxel_size\": %.17g, \"half_width_voxels\": %.9g, \"max_distance_voxels\": %.9g, "
        "\"voxels\": %llu, \"bricks\": %llu, "
        "\"load_seconds\": %.6f, \"setup_seconds\": %.6f, \"engine_seconds\": %.6f, "
        "\"write_seconds\": %.6f, \"total_seconds\": %.6f, \"peak_rss_mib\": %.1f}\n",
        args.mesh.c_str(), triangles.size(), args.threads, static_cast<long long>(grid.dims[0]),
        static_cast<long long>(grid.dims[1]), static_cast<long long>(grid.dims[2]), vs,
        double(half_width), max_distance_voxels, static_cast<unsigned long long>(voxels),
        static_cast<unsigned long long>(leaves), load_s, setup_s, engine_s, write_s, total_s,
        peak_rss_mib());
    js << buf;
    js.close();
    if (!js) {
      std::fprintf(stderr, "topovox_openvdb_baseline: --json %s: cannot write\n",
                   args.json.c_str());
      return 4;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const BaselineArgs args = parse_args(argc, argv);
  try {
    return run(args);
  } catch (const topovox::Error& e) {
    std::fprintf(stderr, "topovox_openvdb_baseline: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox_openvdb_baseline: error: %s\n", e.what());
    return 4;
  }
}
