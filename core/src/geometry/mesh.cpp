// The mesh validation gate and bounds.
#include "topovox/geometry.h"

#include <cmath>
#include <string>

namespace topovox {

void Box3d::extend(const Vec3d& p) {
  for (int a = 0; a < 3; ++a) {
    if (p[a] < lo[a]) lo[a] = p[a];
    if (p[a] > hi[a]) hi[a] = p[a];
  }
}

namespace {

Status invalid(const Mesh& mesh, const std::string& what) {
  const std::string name = mesh.name.empty() ? std::string("mesh") : "mesh '" + mesh.name + "'";
  return {StatusCode::kInvalidArgument, name + ": " + what};
}

Status check_indices(const Mesh& mesh, const std::vector<uint32_t>& indices, const char* field) {
  const uint64_t n = mesh.vertex_count();
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= n) {
      return invalid(mesh, std::string(field) + "[" + std::to_string(i) +
                               "] = " + std::to_string(indices[i]) + " is out of range (" +
                               std::to_string(n) + " vertices)");
    }
  }
  return Status::Ok();
}

// An optional per-vertex array: empty, or `per` finite values per vertex.
Status check_vertex_array(const Mesh& mesh, const std::vector<float>& values, size_t per,
                          const char* field) {
  if (values.empty()) return Status::Ok();
  if (values.size() != per * mesh.vertex_count())
    return invalid(mesh, std::string(field) + " has " + std::to_string(values.size()) +
                             " floats; it must be empty or " + std::to_string(per) +
                             " per vertex (" + std::to_string(per * mesh.vertex_count()) + ")");
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      return invalid(mesh, std::string(field) + "[" + std::to_string(i) + "] (vertex " +
                               std::to_string(i / per) + ") is not finite");
  return Status::Ok();
}

// uvs, colors and face_materials: empty or of their exact size, the floats finite.
Status check_attributes(const Mesh& mesh) {
  if (Status s = check_vertex_array(mesh, mesh.uvs, 2, "uvs"); !s.ok()) return s;
  if (Status s = check_vertex_array(mesh, mesh.colors, 4, "colors"); !s.ok()) return s;
  const size_t primitives = mesh.triangle_count() + mesh.quad_count();
  if (!mesh.face_materials.empty() && mesh.face_materials.size() != primitives)
    return invalid(mesh, "face_materials has " + std::to_string(mesh.face_materials.size()) +
                             " entries; it must be empty or one per primitive (" +
                             std::to_string(primitives) + ")");
  return Status::Ok();
}

}  // namespace

Status validate(const Mesh& mesh, uint64_t max_primitives) {
  if (mesh.positions.size() % 3 != 0)
    return invalid(mesh, "positions has " + std::to_string(mesh.positions.size()) +
                             " floats, not a multiple of 3");
  if (mesh.triangles.size() % 3 != 0)
    return invalid(mesh, "triangles has " + std::to_string(mesh.triangles.size()) +
                             " indices, not a multiple of 3");
  if (mesh.quads.size() % 4 != 0)
    return invalid(
        mesh, "quads has " + std::to_string(mesh.quads.size()) + " indices, not a multiple of 4");
  const uint64_t primitives = mesh.triangle_count() + mesh.quad_count();
  if (primitives == 0) return invalid(mesh, "has no triangles or quads");
  if (primitives > max_primitives)
    return {StatusCode::kResourceExhausted,
            (mesh.name.empty() ? std::string("mesh") : "mesh '" + mesh.name + "'") + ": " +
                std::to_string(primitives) + " primitives exceed the limit of " +
                std::to_string(max_primitives)};
  if (mesh.vertex_count() > uint64_t{0xFFFFFFFF})
    return invalid(mesh, "positions has more than 2^32-1 vertices");
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i])) {
      return invalid(mesh, "positions[" + std::to_string(i) + "] (vertex " + std::to_string(i / 3) +
                               ", " + "xyz"[i % 3] + ") is not finite");
    }
  }
  if (Status s = check_indices(mesh, mesh.triangles, "triangles"); !s.ok()) return s;
  if (Status s = check_indices(mesh, mesh.quads, "quads"); !s.ok()) return s;
  return check_attributes(mesh);
}

Box3d referenced_bounds(const Mesh& mesh) {
  Box3d box;
  for (uint32_t i : mesh.triangles) box.extend(mesh.vertex(i));
  for (uint32_t i : mesh.quads) box.extend(mesh.vertex(i));
  return box;
}

}  // namespace topovox
