// Mesh import: OBJ, PLY, STL, OFF and glTF/GLB through readers of topovox's own, FBX, Collada
// and every other format (and the glTF files outside the reader's subset) through Assimp.
#pragma once

#include <string>
#include <vector>

#include "topovox/attributes.h"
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
// bad indices and trust PLY counts), and so do .obj and .stl (faster: the file is mapped and
// parsed in parallel chunks on oneTBB); everything else through Assimp. The OBJ reader's errors
// name the file and line ("<path>:<line>: ..."): indices that are zero, out of range or reach
// before the first vertex, non-finite or missing coordinates, malformed corners. It reads v (with
// w, divided by it, or r g b), vt, vn, f, p and l (skipped primitives), usemtl and mtllib, and
// ignores o, g, s and the other grouping and display statements. A face of n corners gives n - 2
// triangles: quads are split from the corner Assimp picks; a polygon of more corners that is
// convex in its best-fit plane (no corner of it, projected along its Newell normal, turning
// against the others beyond float rounding) is fanned from its first corner, as Assimp's output
// for it; a concave one is ear-clipped in that plane, so that its triangles cover exactly the
// polygon (not necessarily Assimp's triangles). A concave polygon without area, whose boundary
// meets itself, or of more than 256 corners keeps the fan. A file with free-form geometry
// (cstype, curv, curv2, surf, ...), UTF-16 text or '\' line continuations falls back to Assimp.
// STL: binary (84 + 50 bytes per triangle, as Assimp decides) or ASCII, three vertices per triangle
// as Assimp keeps them; facets of other than 3 vertices and non-finite coordinates are errors.
// glTF 2.0 (.gltf with .bin files or data: URIs, .glb): the file mapped, the default scene's node
// tree (matrix or TRS, composed in double) applied to every primitive of mode 4, 5 or 6 (strips
// and fans as Assimp triangulates them; points and lines counted as skipped), indices u8/u16/u32
// or none, float VEC3 positions at any byteStride. Every count, offset, stride and index is
// checked against the bytes there before anything is allocated; errors name the file and the
// JSON field ("accessors[3].count: ..."). Nodes must form a tree (a node reached twice is an
// error). Morph targets and skins are ignored (the base mesh, as Assimp's PreTransformVertices
// gives it). What the reader does not implement goes to Assimp: glTF 1.0, extensions required
// but KHR_texture_transform and KHR_materials_unlit, Draco, meshopt, KHR_mesh_quantization,
// KHR_materials_pbrSpecularGlossiness, sparse accessors, accessors without a buffer view.
// Thread-safe: each call has its own state.
Mesh load_mesh(const std::string& path, ImportStats* stats = nullptr);

class TextureCache;  // texture_io.h

// What import_mesh reads beside the geometry.
struct ImportOptions {
  // Decode the materials' textures (through `textures` if given, else a cache of this call with
  // `texture_budget` bytes). false: texture paths only (Material::texture_path).
  bool textures = true;
  TextureCache* texture_cache = nullptr;
  uint64_t texture_budget = uint64_t{1} << 30;
  // Read OBJ, STL and glTF/GLB through Assimp, not topovox's readers (comparisons, benchmarks;
  // the environment variable TOPOVOX_ASSIMP=1 does the same for load_mesh and import_mesh).
  bool assimp = false;
  // Keep non-finite coordinates instead of refusing them: for a mesh report (topovox inspect
  // counts the faces that use them), never for voxelize. Everything else is validated as always
  // (validate_for_report in topovox/mesh_report.h).
  bool non_finite_positions = false;
};

// load_mesh with options: of ImportOptions only `assimp` and `non_finite_positions` apply.
Mesh load_mesh(const std::string& path, const ImportOptions& options, ImportStats* stats = nullptr);

// A mesh file with its attributes: mesh.uvs (v = 0 at the texture's top row, as glTF; Assimp's
// and PLY's v-up coordinates are flipped), mesh.colors (linear RGBA), mesh.face_materials (one
// per triangle, indices into `materials`; empty when every triangle has the same one, which
// mesh.material then names).
struct MeshImport {
  Mesh mesh;
  // The file's materials, in its own order (index 0 first; the scene reader appends them to
  // Scene::materials and offsets the indices). A file without materials has none.
  std::vector<Material> materials;
  // Not errors: a texture that is missing, broken or over the budget (its material keeps its base
  // colour), each naming the file. The caller prints them.
  std::vector<std::string> warnings;
  ImportStats stats;
};

// load_mesh with the attributes:
//  - OBJ (topovox's reader, giving what Assimp gave): texture coordinates (then one vertex per
//    triangle corner; a corner without vt gets (0, 1)), vertex colours ("v x y z r g b", opaque;
//    white for vertices without), the material of each face: "DefaultMaterial" (Kd 0.6, the
//    material before any usemtl) first, then the materials in the order the file's mtllib and
//    usemtl lines meet them (a library not found: the model's own .mtl, else a warning; a name no
//    library defines: Assimp's defaults), each with Kd and d (or 1 - Tr) as base colour and
//    map_Kd (options skipped) as texture, beside the model (Windows separators accepted).
//  - STL (topovox's reader): one white "DefaultMaterial"; binary STL with face colours ("COLOR="
//    in the header) goes to Assimp for its colours.
//  - glTF/GLB (topovox's reader, giving what Assimp gives): TEXCOORD_0 (float, or normalized
//    u8/u16), COLOR_0 (VEC3, opaque, or VEC4; float or normalized u8/u16; linear), the material
//    of each primitive: the file's materials in its order (a material without a name is
//    "material N"), then Assimp's default material "material N" for primitives without one, each
//    with pbrMetallicRoughness's baseColorFactor and baseColorTexture (texCoord 0;
//    KHR_texture_transform when extensionsUsed lists it): an image beside the model, or a data:
//    URI or buffer view decoded from memory through the texture cache as "<path>*K" (K counting
//    the embedded images, as Assimp names them).
//  - Assimp (Collada, FBX, glTF outside the subset, ...): UV channel 0, vertex colour set 0,
//    each mesh's material per triangle; per material its name, base colour (glTF's base colour
//    factor, else the diffuse colour), the base colour or else diffuse texture (a path relative
//    to the model file, Windows separators accepted; "*N" a glb's embedded texture N) and its
//    UV transform (AI_MATKEY_UVTRANSFORM, converted to Material::uv_transform in our v-down
//    coordinates).
//  - PLY: vertex colours red, green, blue[, alpha] (integer types: sRGB-encoded over their
//    type's range, e.g. uchar 0..255; float types: linear 0..1; alpha linear), texture
//    coordinates (s, t / u, v / texture_u, texture_v / texture_s, texture_t; v up, flipped), and
//    a face material index ("material_index" or "material", below 65536; one default material
//    "material N" per index up to the largest).
//  - OFF: geometry only.
// Throws what load_mesh throws, and Error(kInvalidArgument) naming the file and the vertex for
// non-finite texture coordinates or colours. Thread-safe as load_mesh (a shared texture cache
// is itself thread-safe).
MeshImport import_mesh(const std::string& path, const ImportOptions& options = {});

}  // namespace topovox::io
