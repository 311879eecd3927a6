// The STL reader that load_mesh and import_mesh use instead of Assimp's: binary STL converted in
// parallel from the mapped file, ASCII STL parsed in parallel chunks; three vertices per triangle,
// nothing merged, as Assimp gives them.
#pragma once

#include <optional>
#include <string>

#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

// Reads `path` as STL: binary when its size is 84 + 50 x the count in its header (as Assimp
// decides), else ASCII when it starts with "solid" (facet normal / outer loop / 3 x vertex /
// endloop / endfacet, any number of solids; normals ignored). Throws Error(kInvalidArgument) for
// a file that is neither, non-finite coordinates ("<path>: triangle N" or "<path>:<line>"), a
// facet without exactly three vertices, or an unreadable vertex line. With `colored_binary` not
// null, a binary file whose header declares face colours ("COLOR=", which only Assimp reads)
// returns nullopt and sets it. With `non_finite_positions` "nan" and "inf" coordinates (and
// binary NaN and infinities) are kept (a mesh report counts them;
// ImportOptions::non_finite_positions).
std::optional<Mesh> read_stl(const std::string& path, ImportStats& stats,
                             bool* colored_binary = nullptr, bool non_finite_positions = false);

}  // namespace topovox::io::detail
