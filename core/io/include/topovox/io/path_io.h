// 2D path input (SVG via tinyxml2, a JSON description via nlohmann json) and raster output
// (PNG/TIFF/EXR through OpenImageIO, and the sparse pixel list as text) for topovox rasterize.
//
// SVG: elements svg, g, path (full path data: every command, absolute and relative, implicit
// repeats, smooth curves, arcs), rect (with rx/ry), circle, ellipse, line, polyline, polygon;
// transform on every element (matrix, translate, scale, rotate, skewX, skewY; nested groups
// compose); viewBox with preserveAspectRatio "none" or the default xMidYMid meet, mapped onto the
// image; presentation attributes and style="" for fill, fill-rule, stroke, stroke-width,
// stroke-linecap, display. Everything else (text, use, images, gradients, units other than px,
// dashes, non-round joins...) is reported in `warnings`, one line per kind with a count, never
// silently dropped. Without a viewBox, user units are pixels.
//
// JSON: {"paths": [{"d": "M 1 1 L 30 20", ...}, {"commands": [["M", x, y], ["L", x, y],
// ["Q", cx, cy, x, y], ["C", c1x, c1y, c2x, c2y, x, y], ["A", rx, ry, rotation_deg, large, sweep,
// x, y], ["Z"]], ...}]} with optional per path "name", "fill" (false, "nonzero", "evenodd"),
// "stroke" (bool, default true), "stroke_width" (pixels, default 0: a centre line),
// "cap" ("butt", "round", "square"), "color" ("#rrggbb" or [r, g, b] or [r, g, b, a]) and
// "transform" ([a, b, c, d, e, f], SVG's matrix order); optional top-level "viewBox":
// [min_x, min_y, width, height]. Coordinates are pixels unless a viewBox is given.
#pragma once

#include <string>
#include <vector>

#include "topovox/io/output.h"
#include "topovox/raster2d.h"

namespace topovox::io {

struct PathImport {
  std::vector<raster2d::Path> paths;
  std::vector<std::string> warnings;  // unsupported features met, one line per kind
};

// Reads `path` (.svg or .json by extension) for an image of width x height pixels (the viewBox
// is fitted to it). The input may be untrusted. Throws Error(kNotFound) for a missing file and
// Error(kInvalidArgument) naming the file, the element (with its line) or JSON field, and the
// attribute: "in.svg: <path id="p3"> (line 7) attribute d: expected a number at offset 14".
PathImport load_paths(const std::string& path, int width, int height);
PathImport parse_svg(const std::string& text, const std::string& display_name, int width,
                     int height);
PathImport parse_path_json(const std::string& text, const std::string& display_name, int width,
                           int height);

// The raster outputs by extension: .png .tif .tiff .exr (images) and .txt (pixel list).
bool is_raster_output(const std::string& path);

struct RasterWriteOptions {
  // false: a one-channel mask (255 where a pixel is set). true: RGBA, each pixel the colour of the
  // last path that set it (needs result.path_of_pixel), transparent elsewhere.
  bool color = false;
  std::vector<std::array<uint8_t, 4>> path_colors;  // by path index, with color
  OutputOptions output;                             // sync (topovox/io/output.h)
};

// Writes `result` to `path` by its extension. .txt: "# topovox raster WIDTH HEIGHT", then one
// "x y" line per pixel in the result's order (rows top to bottom, x ascending); with colour a
// third column, the path index. Images go through OpenImageIO (a module loaded on first use);
// EXR is written as half floats (mask: one channel Y; colour: RGBA). Writes a unique temporary
// file and renames it (topovox/io/output.h). Throws Error naming the path (kInvalidArgument for an
// unknown extension or a path that cannot be written, kResourceExhausted for a full disk, quota or
// file size limit, kInternal for other I/O failures). Memory: one dense image of
// width * height * channels bytes.
void write_raster(const std::string& path, const raster2d::RasterResult& result,
                  const RasterWriteOptions& options = {});

}  // namespace topovox::io
