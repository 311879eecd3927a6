// topovox rasterize: reads paths from SVG or JSON, rasterizes them with a 2D target (paper
// section 4) and writes PNG/TIFF/EXR images and the sparse pixel list.
#include "rasterize.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "cli_args.h"
#include "remote.h"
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
  --server HOST:PORT    rasterize on a topovox-server (the Rasterize RPC); the same outputs
  --deadline S          with --server: give up after S seconds (default: none)
  --stats-json FILE     write counts and timings as JSON
  --quiet               no summary line
)";

[[noreturn]] void usage(const std::string& message) {
  throw Error(StatusCode::kInvalidArgument, message);
}

}  // namespace

int run_rasterize(const std::vector<std::string>& args) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  std::string input, stats_json, paint = "auto", fill_rule, server;
  double deadline = 0;
  std::vector<std::string> outputs;
  int width = 0, height = 0;
  bool color = false, quiet = false;
  raster2d::RasterOptions options;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage(a + ": needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kRasterUsage, stdout);
      return 0;
    } else if (a == "-o" || a == "--output") {
      outputs.push_back(value());
    } else if (a == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      width = int(parse_int(a, v.substr(0, x), 1, raster2d::kMaxRasterSide));
      height = x == std::string::npos
                   ? width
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
      options.target = *t;
    } else if (a == "--paint") {
      paint = value();
      if (paint != "auto" && paint != "stroke" && paint != "fill")
        usage(a + ": must be auto, stroke or fill, got '" + paint + "'");
    } else if (a == "--fill-rule") {
      fill_rule = value();
      if (fill_rule != "nonzero" && fill_rule != "evenodd")
        usage(a + ": must be nonzero or evenodd, got '" + fill_rule + "'");
    } else if (a == "--color" || a == "--colour") {
      color = true;
    } else if (a == "--seed") {
      options.foam_seed = uint64_t(parse_int(a, value(), 0, INT64_MAX));
    } else if (a == "--threads") {
      options.threads = int(parse_int(a, value(), 0, 4096));
    } else if (a == "--max-pixels") {
      options.max_image_pixels = uint64_t(parse_int(a, value(), 1, INT64_MAX));
    } else if (a == "--server") {
      server = value();
    } else if (a == "--deadline") {
      deadline = parse_double(a, value());
    } else if (a == "--stats-json") {
      stats_json = value();
    } else if (a == "--quiet") {
      quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option '" + a + "' (see topovox rasterize --help)");
    } else if (input.empty()) {
      input = a;
    } else {
      usage("more than one INPUT ('" + input + "' and '" + a + "')");
    }
  }
  if (input.empty()) usage("missing INPUT (see topovox rasterize --help)");
  if (outputs.empty()) usage("-o: at least one output is needed");
  if (width == 0) usage("--size: missing (e.g. --size 512 or --size 640x480)");
  for (const std::string& o : outputs)
    if (!io::is_raster_output(o))
      usage("-o " + o + ": unknown output format (use .png .tif .tiff .exr .txt)");
  if (uint64_t(width) * uint64_t(height) > options.max_image_pixels)
    throw Error(StatusCode::kResourceExhausted,
                "--size: " + std::to_string(width) + "x" + std::to_string(height) +
                    " is over --max-pixels " + std::to_string(options.max_image_pixels));

  io::PathImport imported = io::load_paths(input, width, height);
  for (const std::string& w : imported.warnings)
    std::fprintf(stderr, "topovox rasterize: warning: %s: unsupported: %s\n", input.c_str(),
                 w.c_str());
  raster2d::RasterInput in;
  in.width = width;
  in.height = height;
  in.paths = std::move(imported.paths);
  for (raster2d::Path& p : in.paths) {
    if (paint == "stroke") {
      p.fill = false;
      p.stroke = true;
      p.stroke_width = 0;
    } else if (paint == "fill") {
      p.fill = true;
      p.stroke = false;
    }
    if (!fill_rule.empty())
      p.fill_rule =
          fill_rule == "nonzero" ? raster2d::FillRule::kNonZero : raster2d::FillRule::kEvenOdd;
  }
  const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();
  options.path_index = color;
  const raster2d::RasterResult result = server.empty()
                                            ? raster2d::rasterize(in, options)
                                            : remote::rasterize(server, in, options, deadline);

  const auto tw = Clock::now();
  io::RasterWriteOptions wo;
  wo.color = color;
  for (const raster2d::Path& p : in.paths) wo.path_colors.push_back(p.color);
  for (const std::string& o : outputs) io::write_raster(o, result, wo);
  const double write_s = std::chrono::duration<double>(Clock::now() - tw).count();
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string target(raster2d::target2d_info(options.target).name);
  if (!quiet)
    std::printf(
        "topovox: %zu pixels from %zu paths (%llu segments, %llu crossings), %dx%d, target %s: "
        "%.3f s raster, %.3f s write, %.3f s total\n",
        result.pixels.size(), in.paths.size(),
        static_cast<unsigned long long>(result.stats.segments),
        static_cast<unsigned long long>(result.stats.crossings), width, height, target.c_str(),
        result.stats.seconds, write_s, total_s);
  if (!stats_json.empty()) {
    std::ofstream js(stats_json);
    char buf[768];
    std::snprintf(buf, sizeof buf,
                  "{\"input\": \"%s\", \"width\": %d, \"height\": %d, \"target\": \"%s\", "
                  "\"paths\": %zu, \"segments\": %llu, \"crossings\": %llu, \"pixels\": %zu, "
                  "\"load_seconds\": %.6f, \"raster_seconds\": %.6f, \"write_seconds\": %.6f, "
                  "\"total_seconds\": %.6f}\n",
                  input.c_str(), width, height, target.c_str(), in.paths.size(),
                  static_cast<unsigned long long>(result.stats.segments),
                  static_cast<unsigned long long>(result.stats.crossings), result.pixels.size(),
                  load_s, result.stats.seconds, write_s, total_s);
    js << buf;
    if (!js) throw Error(StatusCode::kInternal, "--stats-json " + stats_json + ": cannot write");
  }
  return 0;
}

}  // namespace topovox::cli
