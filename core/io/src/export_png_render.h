// The .png preview's pictures before encoding (export_png_render.cpp): the three-quarter view as
// per-pixel face, depth and colour, its shading, and the slice picture. Separate from the writer so
// that the tests can compare every pixel with a brute-force reference.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "export_png_buffer.h"
#include "topovox/io/voxel_io.h"
#include "topovox/voxel_set.h"

namespace topovox::io::detail {

// Which face of its voxel a pixel shows: the camera sees only the +x, +y and +z faces.
enum PreviewFace : uint8_t { kNoFace = 0, kFacePlusX = 1, kFacePlusY = 2, kFacePlusZ = 3 };

// The view's projection, fitted to the voxels. Camera: looks along (-1,-1,-1) from the +x+y+z side
// with z up. Screen axes, in lattice units: right = (-1, 1, 0) / sqrt(2), up = (-1, -1, 2) /
// sqrt(6), towards the camera = (1, 1, 1); image rows grow downwards.
struct PreviewCamera {
  static constexpr double kInvSqrt2 = 0.70710678118654752440;
  static constexpr double kInvSqrt6 = 0.40824829046386301637;
  double scale = 1;                       // pixels per lattice unit in the screen plane
  double origin_x = 0, origin_y = 0;      // pixel position of lattice point (0,0,0)
  double step_x[3] = {}, step_y[3] = {};  // pixel offset per lattice unit along x, y, z
  double jitter = 0;                      // sample offset range in pixels, 0 for pixel centres

  // Pixel position of lattice point (i,j,k).
  double pixel_x(double i, double j, double k) const {
    return origin_x + i * step_x[0] + j * step_x[1] + k * step_x[2];
  }
  double pixel_y(double i, double j, double k) const {
    return origin_y + i * step_y[0] + j * step_y[1] + k * step_y[2];
  }
  // Where pixel (x, y) samples the picture: its centre, moved by a fixed pseudo-random offset
  // within +-jitter when voxels are smaller than pixels (regular sampling would beat with the
  // voxel lattice into moire rings; jittered sampling turns that into fine noise).
  void sample(int x, int y, double& sx, double& sy) const {
    sx = x + 0.5;
    sy = y + 0.5;
    if (jitter <= 0) return;
    uint32_t h = uint32_t(x) * 0x9E3779B1u ^ uint32_t(y) * 0x85EBCA77u;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    sx += jitter * (double(h & 0xFFFF) * (2.0 / 65536) - 1);
    sy += jitter * (double(h >> 16) * (2.0 / 65536) - 1);
  }
};

// The view before shading, pixel p = x + width * y: the face its sample point shows (the nearest
// exposed +x/+y/+z face containing it; a face is exposed where the neighbouring voxel in its
// direction is empty), that point's depth towards the camera (x + y + z in lattice units: i + j +
// k + 1 + u + v at (u, v) in the unit square of voxel (i,j,k)'s face), and with colour (a set that
// carries it) the RGBA8 colour of the face's voxel. Where face is kNoFace, depth is -infinity.
struct PreviewPixels {
  int width = 0, height = 0;
  PreviewCamera camera;
  BufferOf<double> depth;
  BufferOf<uint8_t> face;
  BufferOf<uint32_t> color;  // empty unless the set carries colour
};

// How render_preview finds what each pixel shows (the same picture either way): tables of the
// nearest voxel per voxel column, band by band (voxels down to a few per pixel), or walking each
// line of sight's bricks front to back (voxels much smaller than pixels). kAuto picks by the
// tables' size.
enum class PreviewCasting { kAuto, kColumnTops, kBrickWalk };

// Renders the view of `voxels` (any brick coordinates within +-2^30, negative ones included) into
// width x height pixels (each in [1, 16384], checked by the caller), fitted with a margin.
// Parallel over bands of image rows (oneTBB); the result does not depend on the thread count or
// the tiling of the set. Memory: 9 bytes per pixel (13 with colour), plus 24 bytes per brick and
// a table of at most 512 KiB per thread (column tops), or at most 40 bytes per brick (brick walk).
PreviewPixels render_preview(const VoxelSet& voxels, int width, int height,
                             PreviewCasting casting = PreviewCasting::kAuto);

// The view's shading: each face kind its own brightness, darker with distance from the camera
// (over the depth range drawn), in the voxel's colour when there is one; the background elsewhere.
class PreviewShading {
 public:
  explicit PreviewShading(const PreviewPixels& pixels);  // finds the depth range, in parallel
  // Rows [y_begin, y_end) as RGB8 into `rgb` (3 * width bytes per row). Thread-safe.
  void rows(int y_begin, int y_end, uint8_t* rgb) const;

 private:
  const PreviewPixels& pixels_;
  double d_min_ = 0, d_range_ = 1;
};

// The whole shaded picture: RGB8, rows top to bottom.
BufferOf<uint8_t> shade_preview(const PreviewPixels& pixels);

// The slice picture of PngOptions (options.slice_axis >= 0) as RGB8. Throws kInvalidArgument
// naming `path` for an axis that is not 0..2 or a layer outside the grid.
BufferOf<uint8_t> render_slice(const VoxelSet& voxels, const PngOptions& options,
                               const std::string& path);

}  // namespace topovox::io::detail
