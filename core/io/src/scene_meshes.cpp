// The scene readers of triangle and quad surfaces: "mesh" and "instances" (a mesh file), "grid"
// (a W x H vertex grid) and "subdivision" (a cage inline or from a file, with creases).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "scene_materials.h"
#include "scene_readers.h"

namespace topovox::io::scene_input {

namespace {

// The mesh file of a "mesh" or "instances" entry, named, with its dimension; `placement` is the
// field that places it ("transform" or "transforms").
Mesh mesh_of_entry(const Fields& f, const GeometryEntry& e, const char* placement) {
  const json& g = e.g;
  f.check_keys(g, {"type", "name", "material", "color", "path", "dimension", placement}, e.where);
  if (!g.contains("path") || !g["path"].is_string()) f.fail(e.where + ".path", "is required");
  // A material named in the scene replaces the file's: only their UVs and colours are kept.
  const bool named = g.contains("material") || g.contains("color");
  Mesh mesh =
      f.load_mesh_file(g["path"].get<std::string>(), e.where,
                       named ? Fields::FileAttributes::kVertex : Fields::FileAttributes::kAll);
  mesh.name = e.name;
  mesh.dimension = f.dimension(g, e.where);
  return mesh;
}

// A mesh whose scene entry names a material: every primitive takes it (the file's are replaced).
void apply_material(const std::optional<uint32_t>& material, Mesh& mesh) {
  if (!material) return;
  mesh.material = *material;
  mesh.face_materials.clear();
}

// A subdivision cage from the mesh file at "path": its triangles and quads as faces.
void cage_from_file(const Fields& f, const GeometryEntry& e, SubdivisionMesh& m) {
  const json& g = e.g;
  if (g.contains("positions") || g.contains("faces"))
    f.fail(e.where + ".path", "give either path or positions and faces");
  if (!g["path"].is_string()) f.fail(e.where + ".path", "must be a string");
  const Mesh mesh =
      f.load_mesh_file(g["path"].get<std::string>(), e.where, Fields::FileAttributes::kNone);
  m.positions = mesh.positions;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    m.face_sizes.push_back(3);
    m.indices.insert(m.indices.end(), &mesh.triangles[3 * t], &mesh.triangles[3 * t] + 3);
  }
  for (size_t q = 0; q < mesh.quad_count(); ++q) {
    m.face_sizes.push_back(4);
    m.indices.insert(m.indices.end(), &mesh.quads[4 * q], &mesh.quads[4 * q] + 4);
  }
}

// A subdivision cage given inline: "positions" and "faces" (lists of vertex indices).
void cage_inline(const Fields& f, const GeometryEntry& e, SubdivisionMesh& m) {
  const json& pos = f.require(e.g, "positions", e.where);
  if (!pos.is_array()) f.fail(e.where + ".positions", "must be an array of [x, y, z]");
  for (size_t k = 0; k < pos.size(); ++k) {
    const std::string pw = e.where + ".positions[" + std::to_string(k) + "]";
    const std::array<float, 3> v = f.floats3(f.vec3(pos[k], pw), pw);
    m.positions.insert(m.positions.end(), v.begin(), v.end());
  }
  const json& faces = f.require(e.g, "faces", e.where);
  if (!faces.is_array()) f.fail(e.where + ".faces", "must be an array of vertex index lists");
  for (size_t i = 0; i < faces.size(); ++i) {
    const std::string fw = e.where + ".faces[" + std::to_string(i) + "]";
    if (!faces[i].is_array()) f.fail(fw, "must be an array of vertex indices");
    m.face_sizes.push_back(uint32_t(faces[i].size()));
    for (size_t k = 0; k < faces[i].size(); ++k)
      m.indices.push_back(f.index(faces[i][k], fw + "[" + std::to_string(k) + "]"));
  }
}

// A crease weight: a number or "inf" (infinitely sharp).
float crease_weight(const Fields& f, const json& j, const std::string& where) {
  if (j.is_string() && j.get<std::string>() == "inf") return std::numeric_limits<float>::infinity();
  return f.single(j, where);
}

// "creases" ([[v0, v1, weight], ...]) and "corners" ([[v, weight], ...]).
void read_creases(const Fields& f, const GeometryEntry& e, SubdivisionMesh& m) {
  const json& g = e.g;
  if (g.contains("creases")) {
    const json& c = g["creases"];
    if (!c.is_array()) f.fail(e.where + ".creases", "must be an array of [v0, v1, weight]");
    for (size_t k = 0; k < c.size(); ++k) {
      const std::string cw = e.where + ".creases[" + std::to_string(k) + "]";
      if (!c[k].is_array() || c[k].size() != 3) f.fail(cw, "must be [v0, v1, weight]");
      m.crease_edges.push_back(f.index(c[k][0], cw + "[0]"));
      m.crease_edges.push_back(f.index(c[k][1], cw + "[1]"));
      m.crease_weights.push_back(crease_weight(f, c[k][2], cw));
    }
  }
  if (g.contains("corners")) {
    const json& c = g["corners"];
    if (!c.is_array()) f.fail(e.where + ".corners", "must be an array of [v, weight]");
    for (size_t k = 0; k < c.size(); ++k) {
      const std::string cw = e.where + ".corners[" + std::to_string(k) + "]";
      if (!c[k].is_array() || c[k].size() != 2) f.fail(cw, "must be [v, weight]");
      m.crease_vertices.push_back(f.index(c[k][0], cw + "[0]"));
      m.vertex_crease_weights.push_back(crease_weight(f, c[k][1], cw));
    }
  }
}

SubdivisionMesh::Boundary boundary(const Fields& f, const GeometryEntry& e) {
  const json& bj = e.g["boundary"];
  const std::string b = bj.is_string() ? bj.get<std::string>() : "";
  const char* names[] = {"none", "smooth", "pin-corners", "pin-boundary", "pin-all"};
  int found = -1;
  for (int k = 0; k < 5; ++k)
    if (b == names[k]) found = k;
  if (found < 0)
    f.fail(e.where + ".boundary",
           "must be one of none, smooth, pin-corners, pin-boundary, pin-all");
  return SubdivisionMesh::Boundary(found);
}

}  // namespace

std::optional<uint32_t> material_of(const Fields& f, const GeometryEntry& e) {
  if (!f.materials()) return std::nullopt;
  return f.materials()->of_geometry(e.g, e.where, e.name);
}

size_t read_mesh(const Fields& f, const GeometryEntry& e, Scene& scene) {
  Mesh mesh = mesh_of_entry(f, e, "transform");
  apply_material(material_of(f, e), mesh);
  if (e.g.contains("transform")) {  // one placement: transformed in place
    const Affine a = f.transform(e.g["transform"], e.where + ".transform");
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      const std::array<float, 3> w = f.floats3(a.apply(mesh.vertex(v)), [&] {
        return e.where + ".transform: it takes vertex " + std::to_string(v);
      });
      std::copy(w.begin(), w.end(), mesh.positions.begin() + long(3 * v));
    }
  }
  const size_t triangles = mesh.triangle_count();
  scene.meshes.push_back(std::move(mesh));
  return triangles;
}

// One prototype, placed by each transform without a copy.
size_t read_instances(const Fields& f, const GeometryEntry& e, Scene& scene) {
  Mesh mesh = mesh_of_entry(f, e, "transforms");
  const std::optional<uint32_t> material = material_of(f, e);
  const json& g = e.g;
  if (!g.contains("transforms") || !g["transforms"].is_array() || g["transforms"].empty())
    f.fail(e.where + ".transforms", "must be a non-empty array of transforms");
  std::vector<Affine> xf;
  for (size_t k = 0; k < g["transforms"].size(); ++k)
    xf.push_back(
        f.transform(g["transforms"][k], e.where + ".transforms[" + std::to_string(k) + "]"));
  const size_t triangles = mesh.triangle_count() * xf.size();
  const uint32_t proto = uint32_t(scene.prototypes.size());
  scene.prototypes.push_back(std::move(mesh));
  for (const Affine& a : xf) scene.instances.push_back({proto, a, material});
  return triangles;
}

// A W x H grid of vertices (row after row) as W-1 x H-1 quads (Embree's GRID geometry in the form
// every engine takes).
size_t read_grid(const Fields& f, const GeometryEntry& e, Scene& scene) {
  const json& g = e.g;
  const std::string& where = e.where;
  f.check_keys(g,
               {"type", "name", "material", "color", "width", "height", "positions", "transform",
                "dimension"},
               where);
  const json& wj = f.require(g, "width", where);
  const json& hj = f.require(g, "height", where);
  if (!wj.is_number_unsigned() || wj.get<uint64_t>() < 2 || wj.get<uint64_t>() > (1u << 16))
    f.fail(where + ".width", "must be an integer in [2, 65536]");
  if (!hj.is_number_unsigned() || hj.get<uint64_t>() < 2 || hj.get<uint64_t>() > (1u << 16))
    f.fail(where + ".height", "must be an integer in [2, 65536]");
  const uint32_t W = wj.get<uint32_t>(), H = hj.get<uint32_t>();
  const json& pos = f.require(g, "positions", where);
  if (!pos.is_array() || pos.size() != uint64_t(W) * H)
    f.fail(where + ".positions",
           "must hold width x height = " + std::to_string(uint64_t(W) * H) + " [x, y, z] points");
  Mesh m;
  m.name = e.name;
  m.dimension = f.dimension(g, where);
  apply_material(material_of(f, e), m);
  const Affine a =
      g.contains("transform") ? f.transform(g["transform"], where + ".transform") : Affine{};
  for (size_t k = 0; k < pos.size(); ++k) {
    const std::string pw = where + ".positions[" + std::to_string(k) + "]";
    const std::array<float, 3> v = f.floats3(a.apply(f.vec3(pos[k], pw)), pw);
    m.positions.insert(m.positions.end(), v.begin(), v.end());
  }
  for (uint32_t y = 0; y + 1 < H; ++y)
    for (uint32_t x = 0; x + 1 < W; ++x)
      m.quads.insert(m.quads.end(),
                     {y * W + x, y * W + x + 1, (y + 1) * W + x + 1, (y + 1) * W + x});
  if (Status st = validate(m); !st.ok()) f.fail(where, st.message());
  const size_t triangles = 2 * m.quad_count();
  scene.meshes.push_back(std::move(m));
  return triangles;
}

void read_subdivision(const Fields& f, const GeometryEntry& e, Scene& scene) {
  const json& g = e.g;
  f.check_keys(g,
               {"type", "name", "material", "color", "path", "positions", "faces", "creases",
                "corners", "boundary", "level_per_voxel", "transform"},
               e.where);
  SubdivisionMesh m;
  m.name = e.name;
  if (const std::optional<uint32_t> material = material_of(f, e)) m.material = *material;
  if (g.contains("path"))
    cage_from_file(f, e, m);
  else
    cage_inline(f, e, m);
  read_creases(f, e, m);
  if (g.contains("boundary")) m.boundary = boundary(f, e);
  if (g.contains("level_per_voxel"))
    m.level_per_voxel = f.single(g["level_per_voxel"], e.where + ".level_per_voxel");
  if (g.contains("transform")) {
    const Affine a = f.transform(g["transform"], e.where + ".transform");
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      const std::array<float, 3> w =
          f.floats3(a.apply({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]}),
                    [&] { return e.where + ".transform: it takes vertex " + std::to_string(v); });
      std::copy(w.begin(), w.end(), m.positions.begin() + long(3 * v));
    }
  }
  if (Status st = validate(m); !st.ok()) f.fail(e.where, st.message());
  scene.subdivision.push_back(std::move(m));
}

}  // namespace topovox::io::scene_input
