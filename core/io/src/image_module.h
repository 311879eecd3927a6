// The image writer of topovox rasterize, in the OpenImageIO module libtopovox_image.so (loaded on
// first use by modules.cpp, like the .png voxel picture).
#pragma once

#include <cstdint>
#include <string>

#include "output_file.h"

namespace topovox::io::detail {

// A dense 8-bit image, rows top to bottom, `channels` interleaved (1: mask, 4: RGBA).
struct ImageBuffer {
  int width = 0, height = 0, channels = 1;
  const uint8_t* pixels = nullptr;
};

// Writes `image` into `out` in the format the extension of out.path() names (.png .tif .tiff
// .exr; EXR as half floats). Throws Error naming out.path() (output_file.h's codes for the writes).
void write_image(FileSink& out, const ImageBuffer& image);

}  // namespace topovox::io::detail
