// The .png preview's encoder: 8-bit RGB pixels to a PNG file with zlib alone, so that a preview
// does not load OpenImageIO's ~250 shared libraries (0.5-1 s and ~120 MiB of a run).
#pragma once

#include <cstdint>

#include "output_file.h"

namespace topovox::io::detail {

// Writes a `width` x `height` RGB8 image (rows top to bottom, 3 * width bytes each) into `out` as
// a PNG (no filter, zlib level `compression_level` 0..9, no interlace). Memory: one output block
// of 256 KiB besides zlib's state. Throws the sink's Error for a failed write, kResourceExhausted
// when zlib has no memory, kInternal for any other zlib failure.
void write_rgb_png(FileSink& out, int width, int height, const uint8_t* rgb, int compression_level);

}  // namespace topovox::io::detail
