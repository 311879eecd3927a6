// Mesh import through Assimp: OBJ, PLY, STL, OFF, glTF/GLB, FBX and every other format it reads.
#pragma once

#include <string>

#include "topovox/geometry.h"

namespace topovox::io {

struct ImportStats {
  size_t meshes = 0;              // meshes in the file's scene
  size_t triangles = 0;           // after triangulation of polygons
  size_t skipped_primitives = 0;  // points and lines (no surface to voxelize)
};

// Loads every mesh of the file's scene graph, node transforms applied, polygons triangulated,
// into one Mesh in world units. Throws Error: kNotFound (no such file), kInvalidArgument
// (unreadable, no triangles, non-finite coordinates, face indices out of range; the message names
// the file). The result is validated (validate(Mesh) is ok). The file may be untrusted.
// ASCII .off and .ply (ASCII and binary) go through topovox's own strict readers (Assimp's clamp
// bad indices and trust PLY counts); everything else through Assimp. Thread-safe: each call has its
// own importer.
Mesh load_mesh(const std::string& path, ImportStats* stats = nullptr);

}  // namespace topovox::io
