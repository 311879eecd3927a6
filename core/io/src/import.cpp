// load_mesh: every format Assimp reads (OFF and PLY through strict readers of our own), flattened
// into one world-space triangle Mesh.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <system_error>

#include "export_formats.h"
#include "gltf_reader.h"
#include "import_materials.h"
#include "import_off.h"
#include "import_ply.h"
#include "obj_reader.h"
#include "stl_reader.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/texture_io.h"
#include "topovox/mesh_report.h"

namespace topovox::io {

namespace {

[[noreturn]] void invalid(const std::string& path, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, path + ": " + what);
}

// UV channel 0 (v flipped: Assimp's v points up), colour set 0 and the material of each
// triangle of every mesh, into `out` (sized for `vertices` and `triangles`); meshes without UVs
// or colours get 0, 0 and opaque white where another mesh has them.
void assimp_attributes(const aiScene& scene, uint64_t vertices, uint64_t triangles, Mesh& out) {
  bool uvs = false, colors = false;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    uvs = uvs || scene.mMeshes[m]->HasTextureCoords(0);
    colors = colors || scene.mMeshes[m]->HasVertexColors(0);
  }
  if (uvs) out.uvs.assign(2 * vertices, 0.0f);
  if (colors) out.colors.assign(4 * vertices, 1.0f);
  out.face_materials.reserve(triangles);
  size_t base = 0;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      if (uvs && mesh.HasTextureCoords(0)) {
        out.uvs[2 * (base + v)] = mesh.mTextureCoords[0][v].x;
        out.uvs[2 * (base + v) + 1] = 1.0f - mesh.mTextureCoords[0][v].y;
      }
      if (colors && mesh.HasVertexColors(0)) {
        const aiColor4D& c = mesh.mColors[0][v];
        std::copy(&c.r, &c.r + 4, out.colors.begin() + long(4 * (base + v)));
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f)
      for (unsigned c = 2; c < mesh.mFaces[f].mNumIndices; ++c)
        out.face_materials.push_back(mesh.mMaterialIndex);
    base += mesh.mNumVertices;
  }
}

// One material for every triangle: Mesh::material says it, face_materials stays empty.
void collapse_uniform_materials(Mesh& m) {
  if (m.face_materials.empty() ||
      !std::all_of(m.face_materials.begin(), m.face_materials.end(),
                   [&](uint32_t k) { return k == m.face_materials[0]; }))
    return;
  m.material = m.face_materials[0];
  m.face_materials.clear();
}

// Attributes: null for geometry only; else the mesh's attributes and the file's materials go
// into it (textures through `cache` if not null).
struct AssimpAttributes {
  MeshImport* into = nullptr;
  TextureCache* cache = nullptr;
};

Mesh load_with_assimp(const std::string& path, ImportStats& stats, AssimpAttributes attributes) {
  // Only the two steps we need: triangulation and baking the node transforms into the vertices.
  // No JoinIdenticalVertices (it dominates load time and the voxelizer does not need shared
  // vertices) and no FindInvalidData / ValidateDataStructure, which would hide or repair NaNs that
  // validate() must see.
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (!scene) invalid(path, std::string("cannot import: ") + importer.GetErrorString());
  if (scene->mNumMeshes == 0) invalid(path, "the file's scene has no meshes");

  // Count first, so that positions and triangles are allocated once.
  static_assert(sizeof(aiVector3D) == 3 * sizeof(float), "aiVector3D must be packed xyz floats");
  uint64_t vertices = 0, triangles = 0, skipped = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    vertices += mesh->mNumVertices;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const unsigned n = mesh->mFaces[f].mNumIndices;
      if (n < 3)
        ++skipped;
      else
        triangles += n - 2;  // after aiProcess_Triangulate n is 3; fans keep us safe otherwise
    }
  }
  if (vertices > uint64_t{0xFFFFFFFF})
    invalid(path, std::to_string(vertices) + " vertices exceed the 2^32-1 index range");

  Mesh out;
  out.name = std::filesystem::path(path).filename().string();
  out.positions.resize(3 * vertices);
  out.triangles.resize(3 * triangles);
  float* pos = out.positions.data();
  uint32_t* tri = out.triangles.data();
  uint32_t base = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (mesh->mNumVertices)
      std::memcpy(pos, mesh->mVertices, sizeof(aiVector3D) * mesh->mNumVertices);
    pos += 3 * size_t(mesh->mNumVertices);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3) continue;
      // An index past this mesh's vertices would silently point into the next mesh.
      for (unsigned c = 0; c < face.mNumIndices; ++c) {
        if (face.mIndices[c] >= mesh->mNumVertices)
          invalid(path, "mesh " + std::to_string(m) + " face " + std::to_string(f) + " index " +
                            std::to_string(face.mIndices[c]) + " is not below its " +
                            std::to_string(mesh->mNumVertices) + " vertices");
      }
      for (unsigned c = 2; c < face.mNumIndices; ++c) {  // a fan; one triangle when n == 3
        tri[0] = base + face.mIndices[0];
        tri[1] = base + face.mIndices[c - 1];
        tri[2] = base + face.mIndices[c];
        tri += 3;
      }
    }
    base += mesh->mNumVertices;
  }
  if (attributes.into) {
    assimp_attributes(*scene, vertices, triangles, out);
    attributes.into->materials =
        detail::assimp_materials(*scene, path, attributes.cache, attributes.into->warnings);
  }
  stats.meshes = scene->mNumMeshes;
  stats.triangles = triangles;
  stats.skipped_primitives = skipped;
  return out;
}

void check_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error(StatusCode::kNotFound, path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) invalid(path, "is a directory, not a mesh file");
}

void check_triangles(const std::string& path, const Mesh& mesh, const ImportStats& counted) {
  if (mesh.triangles.empty())
    invalid(path, "no triangles (" + std::to_string(counted.skipped_primitives) +
                      " point/line primitives skipped)");
}

// The attributes the file gave, before validate(): finite texture coordinates and colours (a
// NaN would otherwise reach the attribute pass), material indices within the file's materials.
void check_attributes(const std::string& path, const MeshImport& in) {
  const Mesh& m = in.mesh;
  const auto finite = [&](const std::vector<float>& values, size_t per, const char* what) {
    for (size_t i = 0; i < values.size(); ++i)
      if (!std::isfinite(values[i]))
        invalid(path, std::string("vertex ") + std::to_string(i / per) + " has a " + what +
                          " that is not finite (" + std::to_string(values[i]) + ")");
  };
  finite(m.uvs, 2, "texture coordinate");
  finite(m.colors, 4, "colour");
  const size_t n = std::max<size_t>(1, in.materials.size());
  for (size_t t = 0; t < m.face_materials.size(); ++t)
    if (m.face_materials[t] >= n)
      invalid(path, "triangle " + std::to_string(t) + " has material " +
                        std::to_string(m.face_materials[t]) + ", not below the file's " +
                        std::to_string(in.materials.size()) + " materials");
  if (m.material >= n)
    invalid(path, "material " + std::to_string(m.material) + " is not below the file's " +
                      std::to_string(in.materials.size()) + " materials");
}

// The fast reader's materials as Materials: base colour (Kd, d), the map_Kd texture beside the
// model (decoded through `cache` if not null).
std::vector<Material> obj_materials(const std::string& path, const detail::ObjAttributes& in,
                                    TextureCache* cache, std::vector<std::string>& warnings) {
  std::vector<Material> out;
  out.reserve(in.materials.size());
  for (const detail::ObjMaterial& m : in.materials) {
    Material material;
    material.name = m.name;
    material.base_color = {m.diffuse[0], m.diffuse[1], m.diffuse[2], m.opacity};
    if (!m.texture.empty()) {
      material.texture_path = detail::resolve_texture(m.texture, path);
      if (cache) material.base_color_texture = cache->file(material.texture_path, warnings);
    }
    out.push_back(std::move(material));
  }
  return out;
}

// An STL file through the fast reader into `out`, with the one white material Assimp gives it;
// false for a binary file with face colours, which only Assimp reads.
bool import_stl(const std::string& path, bool non_finite_positions, MeshImport& out) {
  bool colored = false;
  std::optional<Mesh> mesh = detail::read_stl(path, out.stats, &colored, non_finite_positions);
  if (!mesh) return false;
  out.mesh = std::move(*mesh);
  out.materials.resize(1);
  out.materials[0].name = "DefaultMaterial";
  return true;
}

// An OBJ file through the fast reader into `out`; false if it needs Assimp.
bool import_obj(const std::string& path, TextureCache* cache, bool non_finite_positions,
                MeshImport& out) {
  detail::ObjAttributes obj;
  std::optional<Mesh> mesh = detail::read_obj(path, out.stats, &obj, non_finite_positions);
  if (!mesh) return false;
  out.mesh = std::move(*mesh);
  out.warnings = std::move(obj.warnings);
  out.materials = obj_materials(path, obj, cache, out.warnings);
  return true;
}

// TOPOVOX_ASSIMP=1: every format through Assimp (the fast readers' comparisons and benchmarks).
bool assimp_forced() {
  const char* env = std::getenv("TOPOVOX_ASSIMP");
  return env && std::string(env) == "1";
}

bool gltf_extension(const std::string& ext) {
  return ext == ".gltf" || ext == ".glb";
}

// validate(), or with ImportOptions::non_finite_positions validate_for_report(); an error names
// the file.
void check_mesh(const std::string& path, const Mesh& mesh, const ImportOptions& options) {
  const Status s = options.non_finite_positions ? validate_for_report(mesh) : validate(mesh);
  if (!s.ok()) throw Error(s.code(), path + ": " + s.message());
}

}  // namespace

Mesh load_mesh(const std::string& path, ImportStats* stats) {
  return load_mesh(path, ImportOptions{}, stats);
}

Mesh load_mesh(const std::string& path, const ImportOptions& options, ImportStats* stats) {
  check_file(path);

  // OFF and PLY have their own strict readers: Assimp's OFF reader clamps bad face indices to the
  // last vertex, and its PLY reader trusts the header's counts (gigabytes allocated for a lying
  // header, faces with fewer indices than their count accepted).
  ImportStats counted;
  const std::string ext = detail::lower_extension(path);
  std::optional<Mesh> fast;
  const bool forced = options.assimp || assimp_forced();
  const bool keep = options.non_finite_positions;
  if (ext == ".obj" && !forced) fast = detail::read_obj(path, counted, nullptr, keep);
  if (ext == ".stl" && !forced) fast = detail::read_stl(path, counted, nullptr, keep);
  if (MeshImport gltf;
      gltf_extension(ext) && !forced && detail::read_gltf(path, false, nullptr, gltf)) {
    fast = std::move(gltf.mesh);
    counted = gltf.stats;
  }
  Mesh mesh = fast            ? std::move(*fast)
              : ext == ".off" ? detail::read_off(path, counted)
              : ext == ".ply" ? detail::read_ply(path, counted, nullptr, keep)
                              : load_with_assimp(path, counted, {});
  check_triangles(path, mesh, counted);
  check_mesh(path, mesh, options);
  if (stats) *stats = counted;
  return mesh;
}

MeshImport import_mesh(const std::string& path, const ImportOptions& options) {
  check_file(path);
  MeshImport out;
  std::optional<TextureCache> own;
  TextureCache* cache = options.texture_cache;
  if (options.textures && !cache) cache = &own.emplace(options.texture_budget);
  const std::string ext = detail::lower_extension(path);
  if (ext == ".off") {
    out.mesh = detail::read_off(path, out.stats);
  } else if (ext == ".ply") {
    detail::PlyAttributes attributes;
    out.mesh = detail::read_ply(path, out.stats, &attributes, options.non_finite_positions);
    out.materials.resize(attributes.materials);
    for (uint32_t k = 0; k < attributes.materials; ++k)
      out.materials[k].name = "material " + std::to_string(k);
  } else if (const bool fast = !options.assimp && !assimp_forced();
             !(fast && ext == ".obj" &&
               import_obj(path, options.textures ? cache : nullptr, options.non_finite_positions,
                          out)) &&
             !(fast && ext == ".stl" && import_stl(path, options.non_finite_positions, out)) &&
             !(fast && gltf_extension(ext) &&
               detail::read_gltf(path, true, options.textures ? cache : nullptr, out))) {
    out.mesh = load_with_assimp(path, out.stats, {&out, options.textures ? cache : nullptr});
  }
  check_triangles(path, out.mesh, out.stats);
  collapse_uniform_materials(out.mesh);
  check_attributes(path, out);
  check_mesh(path, out.mesh, options);
  return out;
}

}  // namespace topovox::io
