// The strict ASCII OFF reader that load_mesh uses instead of Assimp's (which clamps out-of-range
// face indices to the last vertex and drops empty faces, logging only).
#pragma once

#include <string>

#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

// Reads an ASCII OFF file ([ST][C][N]OFF; per-vertex extras and face colours are ignored).
// Polygons are fanned from their first vertex, which is exact for the convex faces OFF meshes
// carry in practice; faces of 1 or 2 vertices count as skipped primitives. Throws
// Error(kInvalidArgument, "<path>:<line>: ...") on anything malformed, including indices that are
// out of range; the result is not yet validated (non-finite coordinates are kept for validate()).
Mesh read_off(const std::string& path, ImportStats& stats);

// The whole file in one read (the OFF and PLY readers). Throws Error(kInvalidArgument) naming it.
std::string read_whole_file(const std::string& path);

}  // namespace topovox::io::detail
