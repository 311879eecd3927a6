// The materials of an Assimp scene as topovox Materials (import_mesh): names, base colours,
// base colour textures (files beside the model or embedded in it) and their UV transforms.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "topovox/io/mesh_io.h"

struct aiScene;

namespace topovox::io::detail {

// Every material of `scene` in its order. Textures are decoded through `cache` when it is not
// null (else only their paths are kept); what cannot be read is a warning appended to `warnings`.
// Throws Error(kInvalidArgument) naming `model_path` and the material for a non-finite colour.
std::vector<Material> assimp_materials(const aiScene& scene, const std::string& model_path,
                                       TextureCache* cache, std::vector<std::string>& warnings);

// A texture path of the file as a path on disk: relative to the model's folder, with Windows
// separators ("textures\\wood.jpg", common in OBJ material libraries) tried as '/' when the path
// as written does not exist.
std::string resolve_texture(const std::string& written, const std::string& model_path);

// Assimp's UV transform (its v-up texture space: uv' = T(0.5) S R T(-0.5) T(translation) uv, as
// its TransformUVCoords step applies it) as Material::uv_transform in topovox's v-down space.
std::array<float, 6> uv_transform_from_assimp(float tx, float ty, float sx, float sy,
                                              float rotation);

// The same for a glTF file: Assimp's glTF2 importer encodes KHR_texture_transform its own way
// (see the definition); the result is the extension's matrix T(offset) R(rotation) S(scale).
std::array<float, 6> uv_transform_from_gltf(float tx, float ty, float sx, float sy, float rotation);

}  // namespace topovox::io::detail
