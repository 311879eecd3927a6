// The fast glTF 2.0 reader (.gltf with .bin files or data: URIs, .glb) that load_mesh and
// import_mesh use instead of Assimp's for the common subset; Assimp stays the fallback.
#pragma once

#include <string>

#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

// Reads `path` into `out` as import_mesh's Assimp path would (mesh_io.h says what it reads):
// the default scene's nodes (matrix or TRS, composed in double, applied to the positions), every
// primitive of modes 4, 5 and 6 (strips and fans as Assimp turns them into triangles), points
// and lines counted in out.stats.skipped_primitives; with `attributes` also TEXCOORD_0,
// COLOR_0, the material of each triangle and out.materials (the file's, then the default one
// Assimp appends), textures decoded through `cache` when it is not null. Morph targets and skins
// are ignored (the base mesh in the node's transform, as Assimp's PreTransformVertices gives).
// out.stats.meshes counts the primitives drawn.
// Returns false, with the reason in *declined when given, for a file that needs Assimp: glTF 1.0,
// extensions required that it does not implement, Draco, meshopt, KHR_mesh_quantization,
// KHR_materials_pbrSpecularGlossiness, sparse accessors, accessors without a buffer view,
// matrix accessors, a base colour texture on another UV set than 0. Without "scene" it reads
// scenes[0], as Assimp does; materials are in the file's order (Assimp's in the order primitives
// first name them).
// Throws Error(kInvalidArgument, "<path>: <JSON path>: ...") for malformed files: counts,
// offsets and strides past the bytes there (checked before anything is allocated from them),
// indices out of range, types the specification does not allow, node cycles, missing buffers.
// Throws Error(kResourceExhausted) before allocating the mesh when the node tree draws more than
// 2^32-1 triangles or vertices, or a mesh over 64 times the bytes of the file and its buffers
// and over 1 GiB (a mesh may be drawn by any number of nodes). Non-finite positions are left for
// validate(); base colour factors and texture transforms must be finite as floats. Thread-safe:
// each call has its own state.
bool read_gltf(const std::string& path, bool attributes, TextureCache* cache, MeshImport& out,
               std::string* declined = nullptr);

}  // namespace topovox::io::detail
