// Fuzz target of the 2D path readers, io::parse_svg or io::parse_path_json
// (TOPOVOX_FUZZ_PATH_FORMAT_SVG picks the first; one executable each), then rasterize() on what
// they read at a small size, as `topovox rasterize` does: the readers' transforms, arcs and
// strokes reach the rasterizer in shapes the wire gate's packed paths do not produce.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "topovox/io/path_io.h"

namespace {

constexpr int kWidth = 64, kHeight = 48;  // not square: the viewBox fit has a free axis

// The target and the path-index choice come from the input's bytes (their sum), so that every
// 2D target meets every reader feature without a second input.
topovox::raster2d::RasterOptions options_for(const std::string& text) {
  unsigned sum = 0;
  for (unsigned char c : text) sum += c;
  const auto& targets = topovox::raster2d::target2d_catalogue();
  topovox::raster2d::RasterOptions options;
  options.target = targets[sum % targets.size()].target;
  options.path_index = (sum / targets.size()) % 2 == 1;
  options.threads = 1;
  options.max_segments = 4096;
  return options;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  topovox::fuzz::run_expecting_errors_only([&] {
#ifdef TOPOVOX_FUZZ_PATH_FORMAT_SVG
    topovox::io::PathImport read = topovox::io::parse_svg(text, "fuzz.svg", kWidth, kHeight);
#else
    topovox::io::PathImport read = topovox::io::parse_path_json(text, "fuzz.json", kWidth, kHeight);
#endif
    if (read.paths.empty()) return;
    topovox::raster2d::RasterInput input;
    input.width = kWidth;
    input.height = kHeight;
    input.paths = std::move(read.paths);
    topovox::fuzz::rasterize_and_check(input, options_for(text));
  });
  return 0;
}
