// Scratch files and folders of the fuzz targets (see fuzz_support.h).
#include "fuzz_support.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace topovox::fuzz {

namespace {

// /dev/shm when the machine has it (a tmpfs: no disk I/O per input), else the temp folder.
std::filesystem::path scratch_root() {
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec)) return "/dev/shm";
  return std::filesystem::temp_directory_path();
}

std::string scratch_name(const std::string& suffix) {
  static int serial = 0;
  return (scratch_root() /
          ("topovox-fuzz-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + suffix))
      .string();
}

void write_whole_file(const std::string& path, const char* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, std::streamsize(size));
  out.close();
  if (!out) finding("cannot write the scratch file " + path + " (is the disk full?)");
}

}  // namespace

ScratchFile::ScratchFile(const std::string& extension) : path_(scratch_name(extension)) {}

ScratchFile::~ScratchFile() {
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

const std::string& ScratchFile::write(const uint8_t* data, size_t size) {
  write_whole_file(path_, reinterpret_cast<const char*>(data), size);
  return path_;
}

ScratchDir::ScratchDir() : path_(scratch_name("")) {
  std::error_code ec;
  std::filesystem::create_directory(path_, ec);
  if (ec) finding("cannot create the scratch folder " + path_ + ": " + ec.message());
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void rasterize_and_check(const raster2d::RasterInput& input, raster2d::RasterOptions options) {
  CancelToken token;
  set_deadline_in(token, kDeadlineSeconds);
  options.cancel = &token;
  const raster2d::RasterResult result = raster2d::rasterize(input, options);
  if (result.width != input.width || result.height != input.height)
    finding("rasterize returned a result of another size");
  const auto& pixels = result.pixels;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const raster2d::Pixel p = pixels[i];
    if (p.x < 0 || p.y < 0 || p.x >= input.width || p.y >= input.height)
      finding("rasterize returned pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
              ") outside the image");
    if (i > 0 && !(pixels[i - 1].y < p.y || (pixels[i - 1].y == p.y && pixels[i - 1].x < p.x)))
      finding("rasterize returned pixels out of order or twice at index " + std::to_string(i));
  }
  if (options.path_index) {
    if (result.path_of_pixel.size() != pixels.size())
      finding("rasterize returned " + std::to_string(result.path_of_pixel.size()) +
              " path indices for " + std::to_string(pixels.size()) + " pixels");
    for (uint32_t path : result.path_of_pixel)
      if (path >= input.paths.size())
        finding("rasterize returned path index " + std::to_string(path) + " of " +
                std::to_string(input.paths.size()) + " paths");
  }
}

std::string ScratchDir::add_file(const std::string& name, std::string_view contents) const {
  const std::string path = (std::filesystem::path(path_) / name).string();
  write_whole_file(path, contents.data(), contents.size());
  return path;
}

}  // namespace topovox::fuzz
