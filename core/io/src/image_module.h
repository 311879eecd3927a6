// The image writer of topovox rasterize, in the OpenImageIO module libtopovox_image.so (loaded on
// first use by modules.cpp, like the .png voxel picture).
#pragma once

#include <cstdint>
#include <string>

namespace topovox::io::detail {

// A dense 8-bit image, rows top to bottom, `channels` interleaved (1: mask, 4: RGBA).
struct ImageBuffer {
  int width = 0, height = 0, channels = 1;
  const uint8_t* pixels = nullptr;
};

// Writes `image` to `file_path` in the format its extension names (.png .tif .tiff .exr; EXR as
// half floats), naming `display_path` in errors. Throws Error(kInternal) on failure.
void write_image(const std::string& file_path, const std::string& display_path,
                 const ImageBuffer& image);

}  // namespace topovox::io::detail
