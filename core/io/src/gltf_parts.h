// The pieces of the glTF reader between its files: a primitive checked and counted
// (gltf_import.cpp), written into the flat Mesh (gltf_geometry.cpp), and the materials
// (gltf_materials.cpp).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "gltf_document.h"
#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

enum class GltfMode : uint32_t {
  kPoints = 0,
  kLines = 1,
  kLineLoop = 2,
  kLineStrip = 3,
  kTriangles = 4,
  kTriangleStrip = 5,
  kTriangleFan = 6,
};

// meshes[m].primitives[p], its accessors checked against each other: POSITION float VEC3,
// TEXCOORD_0 and COLOR_0 of POSITION's count, indices below it (checked while they are copied).
struct GltfPrimitive {
  std::string where;  // "meshes[2].primitives[0]", for messages
  GltfMode mode = GltfMode::kTriangles;
  GltfAccessor positions;
  std::optional<GltfAccessor> indices, uvs, colors;
  uint64_t corners = 0;    // the index count, else the vertex count
  uint64_t triangles = 0;  // what Assimp makes of the corners (modes 4, 5, 6), else 0
  uint64_t skipped = 0;    // its point and line faces (modes 0 to 3), else 0
  uint32_t material = 0;   // index into the materials (the default one when it names none)
};

// A 3x4 row-major affine transform, world = m * (x, y, z, 1).
using GltfTransform = std::array<double, 12>;
constexpr GltfTransform kGltfIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

// Each writes the primitive's vertices (or triangles) into `out`, sized for them; in parallel.
void gltf_write_positions(const GltfPrimitive& p, const GltfTransform& world, float* out);
void gltf_write_uvs(const GltfPrimitive& p, float* out);     // 2 per vertex
void gltf_write_colors(const GltfPrimitive& p, float* out);  // 4 per vertex, linear RGBA
// The triangles, 3 indices each offset by `base`; throws Error(kInvalidArgument) naming the
// indices accessor for an index not below the vertex count.
void gltf_write_triangles(const std::string& path, const GltfPrimitive& p, uint32_t base,
                          uint32_t* out);
// What Assimp's glTF importer makes of `corners` corners in `mode`: triangles, point/line faces.
uint64_t gltf_triangle_count(GltfMode mode, uint64_t corners);
uint64_t gltf_skipped_count(GltfMode mode, uint64_t corners);

// The file's materials in order, then Assimp's default material (no name: "material N"), each
// as import_materials.cpp reads Assimp's: base colour factor, base colour texture (a file beside
// the model, a data: URI or a buffer view, these two as "<path>*<k>", k counting the file's
// embedded images as Assimp does) decoded through `cache` when not null, KHR_texture_transform
// when the file lists it in extensionsUsed.
std::vector<Material> gltf_materials(const GltfDocument& doc, TextureCache* cache,
                                     std::vector<std::string>& warnings);

}  // namespace topovox::io::detail
