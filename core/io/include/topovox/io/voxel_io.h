// Voxel file formats, chosen by the output's extension:
//   .binvox  the binvox format (cubic, run-length encoded; see export_binvox.cpp for conventions)
//   .vdb     OpenVDB BoolGrid "voxels"; index (i,j,k) is voxel (i,j,k), its transform maps the
//            voxel centre to world (origin + (i + 0.5) * voxel_size)
//   .vox     MagicaVoxel; grids wider than 256 split into 256^3 models placed by the scene graph
//   .ply     voxel centres as binary little-endian float points, world units
//   .ijk     text: "# origin X Y Z", "# voxel_size S", "# dims NX NY NZ", then "i j k" per voxel
//   .png     a shaded three-quarter view of the voxels (OpenImageIO)
//
// Attributes (attributes.h), written for those the set carries (carried_attributes, voxel_set.h);
// a set without them writes exactly the files above, byte for byte:
//   .ply     vertex properties after x y z: uchar red green blue alpha (sRGB, alpha linear),
//            int material, float nx ny nz, int geometry primitive (kNoIndex as -1)
//   .ijk     a "# columns i j k ..." line after the header naming the extra columns, in the order
//            r g b a material nx ny nz geometry primitive (normals in shortest exact float form)
//   .vdb     grids beside "voxels" with its transform, metadata and active voxels: "color"
//            (Vec3s, linear RGB; alpha is not stored), "material", "geometry", "primitive"
//            (Int32), "normal" (Vec3s)
//   .vox     an RGBA palette chunk: colours quantized in Oklab to at most 255 entries (exact for
//            sets with at most 255 distinct colours; see export_vox_palette.cpp), the error in
//            VoxelWriteReport; with material but no colour, one entry per material (materials in
//            id order; beyond 255 they share entries in turn). Normals and indices are not stored.
//   .binvox  none: a set with attributes is refused (kInvalidArgument, "binvox has no attributes")
//   .png     shaded in the voxel colours when the set has them
#pragma once

#include <string>
#include <vector>

#include "topovox/io/output.h"
#include "topovox/voxel_set.h"

namespace topovox::io {

// The extensions write_voxels understands, with the dot: ".binvox", ".vdb", ...
const std::vector<std::string>& voxel_output_extensions();
bool is_voxel_output(const std::string& path);

struct PngOptions {
  int width = 800;
  int height = 800;
  // A slice picture instead of the three-quarter view: the voxels of layer `slice` across axis
  // `slice_axis` (0 x, 1 y, 2 z; -1: the view), seen from the axis' + side with the other two
  // axes right and up, each voxel a square in its colour, else its material's colour (as in
  // .vox), else one colour; empty voxels of the grid white. slice < 0: the middle layer.
  int slice_axis = -1;
  int64_t slice = -1;
};

// What a write measured, for the caller's statistics.
struct VoxelWriteReport {
  // .vox with colours or materials: palette entries used and the colour error in the palette's
  // space (Oklab plus alpha, Euclidean; Oklab's L spans [0, 1]): mean over the voxels and max.
  int palette_entries = 0;
  double palette_mean_error = 0, palette_max_error = 0;
};

// Writes `voxels` to `path` in the format its extension names (case-insensitive), through a
// unique temporary file renamed into place (topovox/io/output.h): a failed write leaves no partial
// file and an existing file at `path` is either kept or wholly replaced. Throws Error naming the
// path: kInvalidArgument (unknown extension, invalid grid, voxels outside the grid, png size
// outside [1, 16384], a png slice outside the grid, a path that cannot be written, attribute arrays
// that do not match the voxels (attributes_consistent), attributes for .binvox), kResourceExhausted
// (a .binvox cube over 8192 per side, too many voxels for .vox's 2 GiB chunks, out of memory, disk
// full, quota, file size limit), kInternal (any other I/O failure). Memory: at most about one copy
// of the bricks (.vdb: 16 bytes per brick and a batch of 8192 encoded leaves; .png: plus 9 bytes
// per pixel, 13 with colour, 24 per brick and up to 512 KiB per thread, or at most 40 bytes per
// brick when voxels are far smaller than pixels), never dense in the grid. Thread-safe, also for
// the same path (each call writes its own temporary; the last rename wins).
VoxelWriteReport write_voxels(const std::string& path, const VoxelSet& voxels,
                              const PngOptions& png = {}, const OutputOptions& output = {});

// Reads a result back: .ijk (exact grid) and .binvox (grid from its header; cubic D^3). The file
// may be untrusted. Throws Error naming the file (and the line, or the data byte for binvox):
// kNotFound (no such file), kInvalidArgument (malformed input, voxels outside the grid, invalid
// grid, dims over kMaxGridDim; rejected before anything is allocated). The result is one tile of
// bricks sorted by BrickCoord, like voxel_set_from_indices. An .ijk written with attributes (a
// `# columns i j k ...` line, then the extra columns) gives them back in the tile's
// TileAttributes, in the voxel order of attributes.h; a malformed column names line and column.
VoxelSet read_voxels(const std::string& path);

}  // namespace topovox::io
