// The fast Wavefront OBJ reader that load_mesh and import_mesh use instead of Assimp's: the file
// read once, parsed in parallel chunks split at line ends, indices resolved in the same pass.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

// A material as the file's .mtl libraries define it (or as a usemtl names it without a library
// that defines it: then with Assimp's defaults).
struct ObjMaterial {
  std::string name;
  std::array<float, 3> diffuse{0.6f, 0.6f, 0.6f};  // Kd
  float opacity = 1.0f;                            // d (or 1 - Tr)
  std::string texture;                             // map_Kd as written, options removed
};

// What import_mesh reads beside the geometry: texture coordinates (one vertex per triangle corner
// then, as Assimp gives them), vertex colours ("v x y z r g b") and the material of each triangle.
struct ObjAttributes {
  // "DefaultMaterial" first (the material of faces before any usemtl, as in Assimp), then every
  // material in the order the file's mtllib and usemtl lines meet it.
  std::vector<ObjMaterial> materials;
  // .mtl libraries that cannot be read (their materials keep the defaults), naming the file.
  std::vector<std::string> warnings;
};

// Reads `path` as OBJ: v (x y z, x y z w divided by w, or x y z r g b), vt, vn, f (v, v/vt,
// v//vn, v/vt/vn; positive and negative indices; polygons triangulated as mesh_io.h says), p and
// l (counted as skipped primitives), usemtl and mtllib (with `attributes`); o, g, s and other
// grouping or display statements are ignored. Throws Error(kInvalidArgument,
// "<path>:<line>: ...") for indices that are zero or out of range, non-finite or missing
// coordinates, and unreadable statements. Returns nullopt when the file needs Assimp: free-form
// geometry (cstype, curv, curv2, surf and their body statements), UTF-16 text or '\' line
// continuations. With `non_finite_positions` a vertex's "nan" or "inf" coordinates are kept (a
// mesh report counts them; ImportOptions::non_finite_positions).
std::optional<Mesh> read_obj(const std::string& path, ImportStats& stats,
                             ObjAttributes* attributes = nullptr,
                             bool non_finite_positions = false);

// Reads the .mtl file `mtl_path` into `materials`: newmtl, Kd, d, Tr and map_Kd (its options
// skipped); a material the list already holds is updated, a new one appended. Throws
// Error(kInvalidArgument, "<mtl_path>:<line>: ...") for a non-finite colour or opacity.
void read_mtl(const std::string& mtl_path, std::vector<ObjMaterial>& materials);

}  // namespace topovox::io::detail
