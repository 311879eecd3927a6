// Outputs of topovox rasterize: the sparse pixel list as text, and dense images through the
// OpenImageIO module; each written through an OutputFile (unique temporary, checked, renamed).
#include <charconv>

#include "export_formats.h"
#include "image_module.h"
#include "topovox/io/path_io.h"

namespace topovox::io {

namespace {

void write_text(detail::OutputFile& out, const raster2d::RasterResult& r, bool with_index) {
  out.write("# topovox raster " + std::to_string(r.width) + " " + std::to_string(r.height) +
            (with_index ? " (x y path)\n" : " (x y)\n"));
  constexpr size_t kMaxLine = 3 * 12;
  for (size_t i = 0; i < r.pixels.size(); ++i) {
    char* const begin = out.reserve(kMaxLine);
    char* p = begin;
    p = std::to_chars(p, p + 12, r.pixels[i].x).ptr;
    *p++ = ' ';
    p = std::to_chars(p, p + 12, r.pixels[i].y).ptr;
    if (with_index) {
      *p++ = ' ';
      p = std::to_chars(p, p + 12, r.path_of_pixel[i]).ptr;
    }
    *p++ = '\n';
    out.commit(size_t(p - begin));
  }
}

}  // namespace

bool is_raster_output(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".exr" || ext == ".txt";
}

void write_raster(const std::string& path, const raster2d::RasterResult& result,
                  const RasterWriteOptions& options) {
  const std::string ext = detail::lower_extension(path);
  if (!is_raster_output(path))
    throw Error(StatusCode::kInvalidArgument,
                path + ": unknown raster output format (use .png .tif .tiff .exr .txt)");
  if (options.color && result.path_of_pixel.size() != result.pixels.size())
    throw Error(StatusCode::kInvalidArgument,
                path + ": colour output needs the path index of every pixel (path_index)");
  detail::OutputFile out(path, options.output);
  if (ext == ".txt") {
    write_text(out, result, options.color);
  } else {
    const int channels = options.color ? 4 : 1;
    std::vector<uint8_t> dense(size_t(result.width) * size_t(result.height) * size_t(channels), 0);
    for (size_t i = 0; i < result.pixels.size(); ++i) {
      const raster2d::Pixel px = result.pixels[i];
      uint8_t* d = &dense[(size_t(px.y) * size_t(result.width) + size_t(px.x)) * size_t(channels)];
      if (!options.color) {
        *d = 255;
      } else {
        const uint32_t p = result.path_of_pixel[i];
        const std::array<uint8_t, 4> c = p < options.path_colors.size()
                                             ? options.path_colors[p]
                                             : std::array<uint8_t, 4>{255, 255, 255, 255};
        std::copy(c.begin(), c.end(), d);
      }
    }
    detail::write_image(out, {result.width, result.height, channels, dense.data()});
  }
  out.close();
}

}  // namespace topovox::io
