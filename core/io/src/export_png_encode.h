// The .png preview's encoder: 8-bit RGB pixels to a PNG file with zlib alone, so that a preview
// does not load OpenImageIO's ~250 shared libraries (0.5-1 s and ~120 MiB of a run).
#pragma once

#include <cstdint>
#include <functional>

#include "output_file.h"

namespace topovox::io::detail {

// Fills image rows [y_begin, y_end) as RGB8, 3 * width bytes per row, into `rows`. Called
// concurrently for disjoint row ranges.
using RgbRows = std::function<void(int y_begin, int y_end, uint8_t* rows)>;

// Writes a `width` x `height` RGB8 image, rows top to bottom from `rows`, into `out` as a PNG (no
// filter, zlib level `compression_level` 0..9, no interlace). The rows are made and compressed in
// bands of about 128 KiB in parallel (oneTBB), each band its own deflate stream ended on a byte
// boundary, which together form the one zlib stream PNG wants. Memory: the compressed image plus
// two bands per thread. Throws the sink's Error for a failed write, kResourceExhausted when zlib
// has no memory, kInternal for any other zlib failure.
void write_rgb_png(FileSink& out, int width, int height, const RgbRows& rows,
                   int compression_level);

}  // namespace topovox::io::detail
