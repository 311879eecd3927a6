// topovox rasterize: reads paths from SVG or JSON, rasterizes them with a 2D target (paper
// section 4) and writes PNG/TIFF/EXR images and the sparse pixel list.
#include "rasterize.h"

#include <chrono>
#include <cstdio>

#include "cli_args.h"
#include "remote.h"
#include "stats_json.h"
#include "topovox/io/path_io.h"
#include "topovox/raster2d.h"

namespace topovox::cli {

namespace {

constexpr const char* kRasterUsage =
    R"(usage: topovox rasterize INPUT -o OUTPUT [-o OUTPUT ...] --size W[xH] [options]

INPUT is .svg or .json (see README, "2D rasterization"). Outputs by extension: .png .tif .tiff
.exr (a mask, or with --color each pixel in the colour of the last path that set it) and .txt
(the sparse pixel list: a "# topovox raster W H" line, then "x y" per pixel, rows top down).

options:
  --size W[xH]          image size in pixels (H defaults to W); an SVG viewBox is fitted to it
  --target NAME         crosshair-2d (default), cross-diagonal, diamond, square,
                        single-diagonal-2d, foam-2d, tunnel-free-8, center (fills every path)
  --paint auto|stroke|fill
                        auto (default): as the input says (SVG fill/stroke; strokes under one
                        pixel wide as centre lines with the target, wider ones filled); stroke:
                        every path as its centre line; fill: every path filled
  --fill-rule nonzero|evenodd   override every path's fill rule
  --color               colour output (per path) instead of a mask
  --seed N              foam-2d's random points (default 1)
  --threads N           worker threads (default: all cores)
  --max-pixels N        refuse images over N pixels (default 268435456)
  --memory-budget MIB   refuse a local job whose memory estimate is over MIB (default 8192;
                        with --server the server's own budget applies)
  --server HOST:PORT    rasterize on a topovox-server (the Rasterize RPC); the same outputs
  --deadline S          with --server: give up after S seconds (default: none)
  --tls-ca, --tls-cert, --tls-key, --tls-server-name
                        with --server: TLS (as for `topovox voxelize`, see `topovox --help`)
  --token-file FILE     with --server: the bearer token (default: TOPOVOX_TOKEN, else none)
  --stats-json FILE     write counts and timings as JSON
  --sync                fsync every output before renaming it into place (survives a power loss)
  --quiet               no summary line
)";

[[noreturn]] void usage(const std::string& message) {
  throw Error(StatusCode::kInvalidArgument, message);
}

// The command line of `topovox rasterize`, every value checked.
struct RasterArgs {
  std::string input, stats_json, paint = "auto", fill_rule, server;
  double deadline = 0;
  TlsArgs tls;
  std::vector<std::string> outputs;
  int width = 0, height = 0;
  bool color = false, quiet = false;
  io::OutputOptions output;  // --sync
  bool help = false;         // --help came before anything wrong: print the usage, nothing else
  raster2d::RasterOptions options;
};

RasterArgs parse_raster_args(const std::vector<std::string>& args) {
  RasterArgs r;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage(a + ": needs a value");
      return args[++i];
    };
    if (tls_flag(a, value, r.tls)) continue;
    if (a == "--help" || a == "-h") {
      r.help = true;
      return r;
    } else if (a == "-o" || a == "--output") {
      r.outputs.push_back(value());
    } else if (a == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      r.width = int(parse_int(a, v.substr(0, x), 1, raster2d::kMaxRasterSide));
      r.height = x == std::string::npos
                     ? r.width
                     : int(parse_int(a, v.substr(x + 1), 1, raster2d::kMaxRasterSide));
    } else if (a == "--target" || a == "-t") {
      const std::string name = value();
      const auto t = raster2d::parse_target2d(name);
      if (!t) {
        std::string names;
        for (const auto& info : raster2d::target2d_catalogue())
          names += (names.empty() ? "" : ", ") + std::string(info.name);
        usage(a + ": unknown 2D target '" + name + "' (one of " + names + ")");
      }
      r.options.target = *t;
    } else if (a == "--paint") {
      r.paint = value();
      if (r.paint != "auto" && r.paint != "stroke" && r.paint != "fill")
        usage(a + ": must be auto, stroke or fill, got '" + r.paint + "'");
    } else if (a == "--fill-rule") {
      r.fill_rule = value();
      if (r.fill_rule != "nonzero" && r.fill_rule != "evenodd")
        usage(a + ": must be nonzero or evenodd, got '" + r.fill_rule + "'");
    } else if (a == "--color" || a == "--colour") {
      r.color = true;
    } else if (a == "--seed") {
      r.options.foam_seed = uint64_t(parse_int(a, value(), 0, INT64_MAX));
    } else if (a == "--threads") {
      r.options.threads = int(parse_int(a, value(), 0, 4096));
    } else if (a == "--max-pixels") {
      r.options.max_image_pixels = uint64_t(parse_int(a, value(), 1, INT64_MAX));
    } else if (a == "--memory-budget") {
      r.options.memory_budget = uint64_t(parse_int(a, value(), 1, int64_t{1} << 30)) << 20;
    } else if (a == "--server") {
      r.server = value();
    } else if (a == "--deadline") {
      r.deadline = parse_double(a, value());
    } else if (a == "--stats-json") {
      r.stats_json = value();
    } else if (a == "--sync") {
      r.output.sync = true;
    } else if (a == "--quiet") {
      r.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option '" + a + "' (see topovox rasterize --help)");
    } else if (r.input.empty()) {
      r.input = a;
    } else {
      usage("more than one INPUT ('" + r.input + "' and '" + a + "')");
    }
  }
  if (r.input.empty()) usage("missing INPUT (see topovox rasterize --help)");
  if (r.tls.any() && r.server.empty())
    usage("--tls-ca/--tls-cert/--tls-key/--tls-server-name: only with --server");
  if (!r.tls.token_file.empty() && r.server.empty())
    usage("--token-file: only with --server (the token is the server's)");
  if (r.outputs.empty()) usage("-o: at least one output is needed");
  if (r.width == 0) usage("--size: missing (e.g. --size 512 or --size 640x480)");
  for (const std::string& o : r.outputs)
    if (!io::is_raster_output(o))
      usage("-o " + o + ": unknown output format (use .png .tif .tiff .exr .txt)");
  check_output_paths(r.outputs, r.stats_json);
  if (uint64_t(r.width) * uint64_t(r.height) > r.options.max_image_pixels)
    throw Error(StatusCode::kResourceExhausted,
                "--size: " + std::to_string(r.width) + "x" + std::to_string(r.height) +
                    " is over --max-pixels " + std::to_string(r.options.max_image_pixels));

  return r;
}

// The paths of r.input fitted to the image, with --paint and --fill-rule applied.
raster2d::RasterInput load_input(const RasterArgs& r) {
  io::PathImport imported = io::load_paths(r.input, r.width, r.height);
  for (const std::string& w : imported.warnings)
    std::fprintf(stderr, "topovox rasterize: warning: %s: unsupported: %s\n", r.input.c_str(),
                 w.c_str());
  raster2d::RasterInput in;
  in.width = r.width;
  in.height = r.height;
  in.paths = std::move(imported.paths);
  for (raster2d::Path& p : in.paths) {
    if (r.paint == "stroke") {
      p.fill = false;
      p.stroke = true;
      p.stroke_width = 0;
    } else if (r.paint == "fill") {
      p.fill = true;
      p.stroke = false;
    }
    if (!r.fill_rule.empty())
      p.fill_rule =
          r.fill_rule == "nonzero" ? raster2d::FillRule::kNonZero : raster2d::FillRule::kEvenOdd;
  }
  return in;
}

}  // namespace

int run_rasterize(const std::vector<std::string>& args) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const RasterArgs r = parse_raster_args(args);
  if (r.help) {
    std::fputs(kRasterUsage, stdout);
    return 0;
  }
  const raster2d::RasterInput in = load_input(r);
  raster2d::RasterOptions options = r.options;
  const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();
  options.path_index = r.color;
  const raster2d::RasterResult result =
      r.server.empty() ? raster2d::rasterize(in, options)
                       : remote::rasterize(r.server, r.tls, in, options, r.deadline);

  const auto tw = Clock::now();
  io::RasterWriteOptions wo;
  wo.color = r.color;
  wo.output = r.output;
  for (const raster2d::Path& p : in.paths) wo.path_colors.push_back(p.color);
  for (const std::string& o : r.outputs) io::write_raster(o, result, wo);
  const double write_s = std::chrono::duration<double>(Clock::now() - tw).count();
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string target(raster2d::target2d_info(options.target).name);
  if (!r.quiet)
    std::printf(
        "topovox: %zu pixels from %zu paths (%llu segments, %llu crossings), %dx%d, target %s: "
        "%.3f s raster, %.3f s write, %.3f s total\n",
        result.pixels.size(), in.paths.size(),
        static_cast<unsigned long long>(result.stats.segments),
        static_cast<unsigned long long>(result.stats.crossings), r.width, r.height, target.c_str(),
        result.stats.seconds, write_s, total_s);
  if (!r.stats_json.empty())
    write_stats_json(r.stats_json,
                     {{"input", r.input},
                      {"width", r.width},
                      {"height", r.height},
                      {"target", target},
                      {"paths", in.paths.size()},
                      {"segments", result.stats.segments},
                      {"crossings", result.stats.crossings},
                      {"pixels", result.pixels.size()},
                      {"load_seconds", load_s},
                      {"raster_seconds", result.stats.seconds},
                      {"write_seconds", write_s},
                      {"total_seconds", total_s}},
                     r.output);
  return 0;
}

}  // namespace topovox::cli
