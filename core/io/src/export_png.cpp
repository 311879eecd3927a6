// The .png writer (module libtopovox_png.so): an orthographic three-quarter view of the voxels,
// z-buffered and flat-shaded (in the voxels' own colours when the set carries them), or a slice
// picture (export_png_render.h), encoded with zlib (export_png_encode.h).
#include <algorithm>
#include <string>

#include "export_formats.h"
#include "export_png_encode.h"
#include "export_png_render.h"

namespace topovox::io::detail {

namespace {

constexpr int kMaxImageSide = 16384;
// zlib level 0..9. Flat-shaded pictures compress well at a low level: at 800^2 (bunny00 at 1024)
// level 2 takes 12 ms for 200 KB, level 6 45 ms for 147 KB; the Sub and Up filters compress these
// pictures worse than none at every level (bench/results/issue14-preview.md).
constexpr int kPngCompressionLevel = 2;

}  // namespace

void write_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options) {  // in the module
  if (options.width < 1 || options.width > kMaxImageSide || options.height < 1 ||
      options.height > kMaxImageSide)
    throw Error(StatusCode::kInvalidArgument,
                out.path() + ": png size " + std::to_string(options.width) + "x" +
                    std::to_string(options.height) + " is outside [1, " +
                    std::to_string(kMaxImageSide) + "] per side");
  const size_t row_bytes = size_t(options.width) * 3;
  if (options.slice_axis != -1) {
    const BufferOf<uint8_t> rgb = render_slice(voxels, options, out.path());
    write_rgb_png(
        out, options.width, options.height,
        [&](int y_begin, int y_end, uint8_t* rows) {
          std::copy(rgb.begin() + ptrdiff_t(size_t(y_begin) * row_bytes),
                    rgb.begin() + ptrdiff_t(size_t(y_end) * row_bytes), rows);
        },
        kPngCompressionLevel);
    return;
  }
  // Shaded band by band as the encoder compresses them: no whole RGB picture in memory.
  const PreviewPixels pixels = render_preview(voxels, options.width, options.height);
  const PreviewShading shading(pixels);
  write_rgb_png(
      out, options.width, options.height,
      [&](int y_begin, int y_end, uint8_t* rows) { shading.rows(y_begin, y_end, rows); },
      kPngCompressionLevel);
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_png module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_png_write(
    topovox::io::detail::FileSink& out, const topovox::VoxelSet& voxels,
    const topovox::io::PngOptions& options) {
  topovox::io::detail::write_png(out, voxels, options);
}
