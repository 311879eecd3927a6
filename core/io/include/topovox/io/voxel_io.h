// Voxel file formats, chosen by the output's extension:
//   .binvox  the binvox format (cubic, run-length encoded; see export_binvox.cpp for conventions)
//   .vdb     OpenVDB BoolGrid "voxels"; index (i,j,k) is voxel (i,j,k), its transform maps the
//            voxel centre to world (origin + (i + 0.5) * voxel_size)
//   .vox     MagicaVoxel; grids wider than 256 split into 256^3 models placed by the scene graph
//   .ply     voxel centres as binary little-endian float points, world units
//   .ijk     text: "# origin X Y Z", "# voxel_size S", "# dims NX NY NZ", then "i j k" per voxel
//   .png     a shaded three-quarter view of the voxels (OpenImageIO)
#pragma once

#include <string>
#include <vector>

#include "topovox/voxel_set.h"

namespace topovox::io {

// The extensions write_voxels understands, with the dot: ".binvox", ".vdb", ...
const std::vector<std::string>& voxel_output_extensions();
bool is_voxel_output(const std::string& path);

struct PngOptions {
  int width = 800;
  int height = 800;
};

// Writes `voxels` to `path` in the format its extension names (case-insensitive), through a
// unique temporary file renamed into place (topovox/io/output.h): a failed write leaves no partial
// file and an existing file at `path` is either kept or wholly replaced. Throws Error naming the
// path: kInvalidArgument (unknown extension, invalid grid, voxels outside the grid, png size
// outside [1, 16384], a path that cannot be written), kResourceExhausted (a .binvox cube over 8192
// per side, too many voxels for .vox's 2 GiB chunks, out of memory, disk full, quota, file size
// limit), kInternal (any other I/O failure). Memory: at most about one copy of the bricks (.vdb:
// OpenVDB's tree of them; .png: plus 9 bytes per pixel), never dense in the grid. Thread-safe,
// also for the same path (each call writes its own temporary; the last rename wins).
void write_voxels(const std::string& path, const VoxelSet& voxels, const PngOptions& png = {});

// Reads a result back: .ijk (exact grid) and .binvox (grid from its header; cubic D^3). The file
// may be untrusted. Throws Error naming the file (and the line, or the data byte for binvox):
// kNotFound (no such file), kInvalidArgument (malformed input, voxels outside the grid, invalid
// grid, dims over kMaxGridDim; rejected before anything is allocated). The result is one tile of
// bricks sorted by BrickCoord, like voxel_set_from_indices.
VoxelSet read_voxels(const std::string& path);

}  // namespace topovox::io
