// read_gltf (gltf_reader.h): what the file uses checked against what the reader implements, the
// default scene's node tree flattened into draws, every primitive checked and counted, then the
// Mesh allocated once and written in parallel.
#include <algorithm>
#include <filesystem>
#include <map>

#include "gltf_parts.h"
#include "gltf_reader.h"
#include "topovox/status.h"

namespace topovox::io::detail {

namespace {

using nlohmann::json;

// Extensions the reader implements (or that change nothing it reads) when a file requires them.
bool implemented(const std::string& extension) {
  return extension == "KHR_texture_transform" || extension == "KHR_materials_unlit";
}

// Extensions that change what the reader would read, even when only used: Assimp's business.
bool declined_when_used(const std::string& extension) {
  return extension == "KHR_draco_mesh_compression" || extension == "EXT_meshopt_compression" ||
         extension == "KHR_mesh_quantization" || extension == "KHR_materials_pbrSpecularGlossiness";
}

void check_extensions(const GltfDocument& doc) {
  for (const auto& [list, required] :
       {std::pair("extensionsRequired", true), std::pair("extensionsUsed", false)}) {
    const auto it = doc.root().find(list);
    if (it == doc.root().end()) continue;
    if (!it->is_array()) gltf_refuse(doc.path(), list, "must be an array");
    for (const json& e : *it) {
      if (!e.is_string()) gltf_refuse(doc.path(), list, "must hold strings");
      const std::string name = e.get<std::string>();
      if (declined_when_used(name) || (required && !implemented(name)))
        throw GltfDecline{std::string(list) + " names " + name};
    }
  }
}

GltfTransform compose(const GltfTransform& a, const GltfTransform& b) {
  GltfTransform c{};
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) {
      double v = col == 3 ? a[size_t(4 * r + 3)] : 0.0;
      for (int k = 0; k < 3; ++k) v += a[size_t(4 * r + k)] * b[size_t(4 * k + col)];
      c[size_t(4 * r + col)] = v;
    }
  return c;
}

// nodes[i]'s local transform: its matrix (column-major), else T R S (the quaternion as written,
// unnormalized, as Assimp takes it).
GltfTransform local_transform(const std::string& path, const json& node, const std::string& at) {
  if (node.contains("matrix")) {
    const std::vector<double> m = gltf_numbers(path, node, "matrix", at, 16, {});
    return {m[0], m[4], m[8], m[12], m[1], m[5], m[9], m[13], m[2], m[6], m[10], m[14]};
  }
  const std::vector<double> t = gltf_numbers(path, node, "translation", at, 3, {0, 0, 0});
  const std::vector<double> q = gltf_numbers(path, node, "rotation", at, 4, {0, 0, 0, 1});
  const std::vector<double> s = gltf_numbers(path, node, "scale", at, 3, {1, 1, 1});
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
                       2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                       2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  GltfTransform m{};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m[size_t(4 * row + col)] = r[3 * row + col] * s[size_t(col)];
    m[size_t(4 * row + 3)] = t[size_t(row)];
  }
  return m;
}

struct Draw {
  uint64_t mesh;
  GltfTransform world;
};

// The meshes the default scene draws, each with its node's world transform. The nodes must form
// a tree (the specification's rule): a node met twice is refused, so neither a cycle nor a node
// shared by many parents can multiply what a small file draws.
std::vector<Draw> scene_draws(const GltfDocument& doc) {
  const std::string& path = doc.path();
  // No "scene": the first one, as Assimp takes it.
  const uint64_t scene = gltf_uint(path, doc.root(), "scene", "(the document)", 0);
  const json& s = doc.element("scenes", scene, "scene");
  const std::string scene_at = "scenes[" + std::to_string(scene) + "]";
  std::vector<std::pair<uint64_t, GltfTransform>> stack;  // explicit: deep trees are input
  const auto push_children = [&](const json& owner, const std::string& at,
                                 const GltfTransform& world, const char* key) {
    const auto it = owner.find(key);
    if (it == owner.end()) return;
    if (!it->is_array()) gltf_refuse(path, at + "." + key, "must be an array");
    for (size_t k = it->size(); k-- > 0;) {
      const std::string where = at + "." + key + "[" + std::to_string(k) + "]";
      if (!(*it)[k].is_number_unsigned()) gltf_refuse(path, where, "must be a node index");
      const uint64_t node = (*it)[k].get<uint64_t>();
      doc.element("nodes", node, where);
      stack.emplace_back(node, world);
    }
  };
  push_children(s, scene_at, kGltfIdentity, "nodes");
  std::vector<bool> seen(doc.count("nodes"), false);
  std::vector<Draw> draws;
  while (!stack.empty()) {
    const auto [index, parent] = stack.back();
    stack.pop_back();
    const std::string at = "nodes[" + std::to_string(index) + "]";
    if (seen[index])
      gltf_refuse(path, at, "is reached twice from the scene (a cycle or two parents)");
    seen[index] = true;
    const json& node = doc.root()["nodes"][index];
    const GltfTransform world = compose(parent, local_transform(path, node, at));
    if (node.contains("mesh")) {
      const uint64_t mesh = gltf_uint(path, node, "mesh", at);
      doc.element("meshes", mesh, at + ".mesh");
      draws.push_back({mesh, world});
    }
    push_children(node, at, world, "children");
  }
  return draws;
}

// The accessor of attribute `name` of the primitive at `where`, if it has one.
std::optional<GltfAccessor> attribute(const GltfDocument& doc, const json& attributes,
                                      const char* name, const std::string& where) {
  const auto it = attributes.find(name);
  if (it == attributes.end()) return std::nullopt;
  const std::string at = where + ".attributes." + name;
  if (!it->is_number_unsigned()) gltf_refuse(doc.path(), at, "must be an accessor index");
  return doc.accessor(it->get<uint64_t>(), at);
}

bool float_or_normalized_unsigned(const GltfAccessor& a) {
  return (a.component == GltfComponent::kFloat && !a.normalized) ||
         (a.normalized && (a.component == GltfComponent::kUnsignedByte ||
                           a.component == GltfComponent::kUnsignedShort));
}

void check_vertex_attribute(const GltfDocument& doc, const GltfAccessor& a, const char* name,
                            bool vec3_allowed, const GltfPrimitive& p) {
  const std::string at = "accessors[" + std::to_string(a.index) + "]";
  const bool shape = vec3_allowed ? a.components == 3 || a.components == 4 : a.components == 2;
  if (!float_or_normalized_unsigned(a) || !shape)
    gltf_refuse(doc.path(), at,
                std::string(name) + " of " + p.where +
                    " must be float or normalized unsigned byte/short " +
                    (vec3_allowed ? "VEC3 or VEC4" : "VEC2"));
  if (a.count != p.positions.count)
    gltf_refuse(doc.path(), at + ".count",
                std::string(name) + " of " + p.where + " has " + std::to_string(a.count) +
                    " elements, POSITION " + std::to_string(p.positions.count));
}

GltfPrimitive read_primitive(const GltfDocument& doc, const json& prim, const std::string& where,
                             bool attributes, uint32_t default_material) {
  const std::string& path = doc.path();
  if (!prim.is_object()) gltf_refuse(path, where, "must be an object");
  GltfPrimitive p;
  p.where = where;
  const uint64_t mode = gltf_uint(path, prim, "mode", where, 4);
  if (mode > 6) gltf_refuse(path, where + ".mode", std::to_string(mode) + " is not a glTF mode");
  p.mode = GltfMode(mode);
  if (const json* ext = gltf_object(path, prim, "extensions", where))
    if (ext->contains("KHR_draco_mesh_compression")) throw GltfDecline{where + " is Draco"};
  const json* attrs = gltf_object(path, prim, "attributes", where);
  if (!attrs) gltf_refuse(path, where + ".attributes", "is missing");
  std::optional<GltfAccessor> positions = attribute(doc, *attrs, "POSITION", where);
  if (!positions) throw GltfDecline{where + " has no POSITION"};
  if (positions->component != GltfComponent::kFloat || positions->components != 3)
    throw GltfDecline{where + ".attributes.POSITION is not float VEC3 (quantized)"};
  p.positions = *positions;
  if (prim.contains("indices")) {
    p.indices = doc.accessor(gltf_uint(path, prim, "indices", where), where + ".indices");
    const GltfComponent c = p.indices->component;
    if (p.indices->components != 1 || p.indices->normalized ||
        !(c == GltfComponent::kUnsignedByte || c == GltfComponent::kUnsignedShort ||
          c == GltfComponent::kUnsignedInt))
      gltf_refuse(path, "accessors[" + std::to_string(p.indices->index) + "]",
                  "the indices of " + where + " must be unsigned byte, short or int SCALAR");
  }
  p.corners = p.indices ? p.indices->count : p.positions.count;
  p.triangles = gltf_triangle_count(p.mode, p.corners);
  p.skipped = gltf_skipped_count(p.mode, p.corners);
  if (!attributes) return p;
  p.uvs = attribute(doc, *attrs, "TEXCOORD_0", where);
  if (p.uvs) check_vertex_attribute(doc, *p.uvs, "TEXCOORD_0", false, p);
  p.colors = attribute(doc, *attrs, "COLOR_0", where);
  if (p.colors) check_vertex_attribute(doc, *p.colors, "COLOR_0", true, p);
  p.material = default_material;
  if (prim.contains("material")) {
    const uint64_t m = gltf_uint(path, prim, "material", where);
    doc.element("materials", m, where + ".material");
    p.material = uint32_t(m);
  }
  return p;
}

// Every primitive of meshes[index], read once however many nodes draw it.
const std::vector<GltfPrimitive>& mesh_primitives(
    const GltfDocument& doc, uint64_t index, bool attributes,
    std::map<uint64_t, std::vector<GltfPrimitive>>& read) {
  if (const auto it = read.find(index); it != read.end()) return it->second;
  const std::string where = "meshes[" + std::to_string(index) + "]";
  const json& mesh = doc.root()["meshes"][index];
  const auto prims = mesh.find("primitives");
  if (prims == mesh.end() || !prims->is_array())
    gltf_refuse(doc.path(), where + ".primitives", "must be an array");
  std::vector<GltfPrimitive> out;
  const uint32_t default_material = uint32_t(doc.count("materials"));
  for (size_t p = 0; p < prims->size(); ++p)
    out.push_back(read_primitive(doc, (*prims)[p], where + ".primitives[" + std::to_string(p) + "]",
                                 attributes, default_material));
  return read.emplace(index, std::move(out)).first->second;
}

struct Piece {
  const GltfPrimitive* primitive;
  const GltfTransform* world;
  uint64_t first_vertex, first_triangle;
};

// The mesh of every piece, allocated once for the counts the pieces hold (each bounded by the
// bytes of its accessors) and written piece by piece.
void write_mesh(const GltfDocument& doc, const std::vector<Piece>& pieces, uint64_t vertices,
                uint64_t triangles, bool attributes, MeshImport& out) {
  Mesh& mesh = out.mesh;
  bool uvs = false, colors = false;
  for (const Piece& piece : pieces) {
    uvs = uvs || piece.primitive->uvs;
    colors = colors || piece.primitive->colors;
  }
  mesh.positions.resize(3 * vertices);
  mesh.triangles.resize(3 * triangles);
  if (uvs) mesh.uvs.assign(2 * vertices, 0.0f);
  if (colors) mesh.colors.assign(4 * vertices, 1.0f);
  if (attributes) mesh.face_materials.resize(triangles);
  for (const Piece& piece : pieces) {
    const GltfPrimitive& p = *piece.primitive;
    gltf_write_positions(p, *piece.world, mesh.positions.data() + 3 * piece.first_vertex);
    gltf_write_triangles(doc.path(), p, uint32_t(piece.first_vertex),
                         mesh.triangles.data() + 3 * piece.first_triangle);
    if (p.uvs) gltf_write_uvs(p, mesh.uvs.data() + 2 * piece.first_vertex);
    if (p.colors) gltf_write_colors(p, mesh.colors.data() + 4 * piece.first_vertex);
    if (attributes)
      std::fill_n(mesh.face_materials.begin() + long(piece.first_triangle), p.triangles,
                  p.material);
  }
}

// Nodes may draw one mesh, and primitives one accessor, any number of times, so the mesh is not
// bounded by the file's bytes as every other reader's is. Refused before anything is allocated
// (kResourceExhausted): a mesh over 64 times the bytes of the file and its buffers and over
// kMaxDrawnMeshBytes, or more than 2^32-1 triangles (more than 2^32-1 vertices are refused while
// they are counted, naming the primitive: a corner is a 32-bit index).
constexpr uint64_t kMaxDrawnMeshBytes = uint64_t{1} << 30;

void check_output_size(const GltfDocument& doc, uint64_t vertices, uint64_t triangles,
                       bool attributes) {
  // Positions, uvs and colours per vertex; corners and a material per triangle (at most).
  const uint64_t bytes = vertices * (attributes ? 12 + 8 + 16 : 12) + triangles * (12 + 4);
  const uint64_t allowed = std::max(kMaxDrawnMeshBytes, 64 * doc.input_bytes());
  if (triangles > uint64_t{0xFFFFFFFF} || bytes > allowed)
    throw Error(StatusCode::kResourceExhausted,
                doc.path() + ": the scene draws " + std::to_string(triangles) + " triangles and " +
                    std::to_string(vertices) + " vertices (" + std::to_string(bytes >> 20) +
                    " MiB), over " + std::to_string(allowed >> 20) +
                    " MiB (nodes drawing a mesh many times)");
}

void read_into(const GltfDocument& doc, bool attributes, TextureCache* cache, MeshImport& out) {
  check_extensions(doc);
  const std::vector<Draw> draws = scene_draws(doc);
  std::map<uint64_t, std::vector<GltfPrimitive>> read;
  // The totals first, and the pieces (one per drawn primitive) only once the mesh they make is
  // within its bound: many nodes drawing many tiny primitives would otherwise fill the list first.
  uint64_t vertices = 0, triangles = 0;
  for (const Draw& d : draws)
    for (const GltfPrimitive& p : mesh_primitives(doc, d.mesh, attributes, read)) {
      ++out.stats.meshes;
      out.stats.skipped_primitives += p.skipped;
      if (p.triangles == 0) continue;  // points and lines: counted, not kept
      vertices += p.positions.count;
      triangles += p.triangles;
      if (vertices > uint64_t{0xFFFFFFFF})
        gltf_refuse(
            doc.path(), p.where,
            "the scene draws more than 2^32-1 vertices (" + std::to_string(vertices) + " so far)");
    }
  check_output_size(doc, vertices, triangles, attributes);
  std::vector<Piece> pieces;
  uint64_t first_vertex = 0, first_triangle = 0;
  for (const Draw& d : draws)
    for (const GltfPrimitive& p : read.at(d.mesh)) {
      if (p.triangles == 0) continue;
      pieces.push_back({&p, &d.world, first_vertex, first_triangle});
      first_vertex += p.positions.count;
      first_triangle += p.triangles;
    }
  out.stats.triangles = triangles;
  if (attributes) out.materials = gltf_materials(doc, cache, out.warnings);
  out.mesh.name = std::filesystem::path(doc.path()).filename().string();
  write_mesh(doc, pieces, vertices, triangles, attributes, out);
}

}  // namespace

bool read_gltf(const std::string& path, bool attributes, TextureCache* cache, MeshImport& out,
               std::string* declined) {
  try {
    const GltfDocument doc(path);
    read_into(doc, attributes, cache, out);
    return true;
  } catch (const GltfDecline& d) {
    if (declined) *declined = d.reason;
    out = MeshImport();
    return false;
  }
}

}  // namespace topovox::io::detail
