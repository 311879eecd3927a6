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

// Writes `voxels` to `path` in the format its extension names. Writes to path + ".tmp" first and
// renames, so a failed write leaves no partial file. Throws Error (kInvalidArgument: unknown
// extension; kInternal: I/O failure, naming the path).
void write_voxels(const std::string& path, const VoxelSet& voxels, const PngOptions& png = {});

// Reads a result back: .ijk (exact grid) and .binvox (grid from its header). Throws Error naming
// the file and line on malformed input; rejects dims over kMaxGridDim before allocating.
VoxelSet read_voxels(const std::string& path);

}  // namespace topovox::io
