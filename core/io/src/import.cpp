// load_mesh: every format Assimp reads (OFF and PLY through strict readers of our own), flattened
// into one world-space triangle Mesh.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "export_formats.h"
#include "import_off.h"
#include "import_ply.h"
#include "topovox/io/mesh_io.h"

namespace topovox::io {

namespace {

[[noreturn]] void invalid(const std::string& path, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, path + ": " + what);
}

Mesh load_with_assimp(const std::string& path, ImportStats& stats) {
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
  stats.meshes = scene->mNumMeshes;
  stats.triangles = triangles;
  stats.skipped_primitives = skipped;
  return out;
}

}  // namespace

Mesh load_mesh(const std::string& path, ImportStats* stats) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error(StatusCode::kNotFound, path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) invalid(path, "is a directory, not a mesh file");

  // OFF and PLY have their own strict readers: Assimp's OFF reader clamps bad face indices to the
  // last vertex, and its PLY reader trusts the header's counts (gigabytes allocated for a lying
  // header, faces with fewer indices than their count accepted).
  ImportStats counted;
  const std::string ext = detail::lower_extension(path);
  Mesh mesh = ext == ".off"   ? detail::read_off(path, counted)
              : ext == ".ply" ? detail::read_ply(path, counted)
                              : load_with_assimp(path, counted);
  if (mesh.triangles.empty())
    invalid(path, "no triangles (" + std::to_string(counted.skipped_primitives) +
                      " point/line primitives skipped)");
  if (Status s = validate(mesh); !s.ok()) throw Error(s.code(), path + ": " + s.message());
  if (stats) *stats = counted;
  return mesh;
}

}  // namespace topovox::io
