// assimp_materials (import_materials.h): Assimp's material properties read into Materials, the
// texture of each found beside the model file or among its embedded textures.
#include "import_materials.h"

#include <assimp/material.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "topovox/io/texture_io.h"

namespace topovox::io::detail {

namespace {

using Mat3 = std::array<double, 9>;  // row-major 3x3, homogeneous 2D

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      for (int col = 0; col < 3; ++col)
        c[size_t(3 * r + col)] += a[size_t(3 * r + k)] * b[size_t(3 * k + col)];
  return c;
}

Mat3 translate(double x, double y) {
  return {1, 0, x, 0, 1, y, 0, 0, 1};
}

// The material's base colour: glTF's base colour factor, else the diffuse colour with the
// opacity as alpha (OBJ's "d"); white when neither is given.
std::array<float, 4> base_color(const aiMaterial& m) {
  aiColor4D c(1, 1, 1, 1);
  if (m.Get(AI_MATKEY_BASE_COLOR, c) != AI_SUCCESS) {
    m.Get(AI_MATKEY_COLOR_DIFFUSE, c);
    float opacity = 1;
    if (m.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS) c.a = opacity;
  }
  return {c.r, c.g, c.b, c.a};
}

}  // namespace

std::string resolve_texture(const std::string& written, const std::string& model_path) {
  const std::filesystem::path dir = std::filesystem::path(model_path).parent_path();
  const auto beside = [&](const std::string& p) {
    const std::filesystem::path path(p);
    return (path.is_absolute() ? path : dir / path).lexically_normal().string();
  };
  std::string path = beside(written);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec) && written.find('\\') != std::string::npos) {
    std::string slashed = written;
    std::replace(slashed.begin(), slashed.end(), '\\', '/');
    path = beside(slashed);
  }
  return path;
}

namespace {

// The embedded texture `tex` (compressed bytes with a format hint, or raw ARGB8888 texels).
std::shared_ptr<const Texture> embedded(const aiTexture& tex, const std::string& key,
                                        TextureCache& cache, std::vector<std::string>& warnings) {
  if (tex.mHeight == 0) {
    std::string hint(tex.achFormatHint, strnlen(tex.achFormatHint, sizeof tex.achFormatHint));
    if (hint == "jpeg") hint = "jpg";
    return cache.encoded(key, tex.pcData, tex.mWidth, hint.empty() ? "png" : hint, warnings);
  }
  std::vector<uint8_t> rgba(4 * size_t(tex.mWidth) * size_t(tex.mHeight));
  for (size_t i = 0; i < rgba.size() / 4; ++i) {
    const aiTexel& t = tex.pcData[i];
    rgba[4 * i] = t.r, rgba[4 * i + 1] = t.g, rgba[4 * i + 2] = t.b, rgba[4 * i + 3] = t.a;
  }
  return cache.rgba8(key, tex.mWidth, tex.mHeight, rgba.data(), warnings);
}

bool gltf_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".gltf" || ext == ".glb";
}

// The base colour (else diffuse) texture of `m`, its path and its UV transform.
void read_texture(const aiScene& scene, const aiMaterial& m, const std::string& model_path,
                  TextureCache* cache, std::vector<std::string>& warnings, Material& out) {
  for (const aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
    aiString written;
    if (m.GetTextureCount(type) == 0 || m.GetTexture(type, 0, &written) != AI_SUCCESS) continue;
    aiUVTransform t;
    if (m.Get(AI_MATKEY_UVTRANSFORM(type, 0), t) == AI_SUCCESS)
      out.uv_transform =
          (gltf_file(model_path) ? uv_transform_from_gltf : uv_transform_from_assimp)(
              t.mTranslation.x, t.mTranslation.y, t.mScaling.x, t.mScaling.y, t.mRotation);
    if (const aiTexture* tex = scene.GetEmbeddedTexture(written.C_Str())) {
      out.texture_path = model_path + written.C_Str();  // "model.glb*0"
      if (cache) out.base_color_texture = embedded(*tex, out.texture_path, *cache, warnings);
    } else {
      out.texture_path = resolve_texture(written.C_Str(), model_path);
      if (cache) out.base_color_texture = cache->file(out.texture_path, warnings);
    }
    return;
  }
}

}  // namespace

std::array<float, 6> uv_transform_from_assimp(float tx, float ty, float sx, float sy,
                                              float rotation) {
  const double c = std::cos(double(rotation)), s = std::sin(double(rotation));
  const Mat3 rotate{c, -s, 0, s, c, 0, 0, 0, 1};
  const Mat3 scale{double(sx), 0, 0, 0, double(sy), 0, 0, 0, 1};
  const Mat3 assimp =
      multiply(translate(0.5, 0.5),
               multiply(scale, multiply(rotate, multiply(translate(-0.5, -0.5),
                                                         translate(double(tx), double(ty))))));
  const Mat3 flip_v{1, 0, 0, 0, -1, 1, 0, 0, 1};  // (u, v) -> (u, 1 - v), its own inverse
  const Mat3 m = multiply(flip_v, multiply(assimp, flip_v));
  return {float(m[0]), float(m[1]), float(m[2]), float(m[3]), float(m[4]), float(m[5])};
}

std::array<float, 6> uv_transform_from_gltf(float tx, float ty, float sx, float sy,
                                            float rotation) {
  // Assimp 5.2's glTF2 importer stores KHR_texture_transform's (offset, rotation, scale) as
  // mScaling = scale, mRotation = -rotation, mTranslation.x = sx / 2 (1 - c + s) + offset.x and
  // mTranslation.y = sy / 2 (s + c - 1) + 1 - sy - offset.y (c, s: cosine and sine of the
  // rotation): a change of origin to its v-up space that TransformUVCoords' pivot at (0.5, 0.5)
  // does not undo. Solved back for the extension's values, whose matrix T R S is then ours as it
  // is (glTF's UV space is topovox's).
  const double r = -double(rotation), c = std::cos(r), s = std::sin(r);
  const double ox = double(tx) - 0.5 * sx * (1 - c + s);
  const double oy = 0.5 * sy * (s + c - 1) + 1 - sy - double(ty);
  return {float(c * sx), float(s * sy), float(ox), float(-s * sx), float(c * sy), float(oy)};
}

std::vector<Material> assimp_materials(const aiScene& scene, const std::string& model_path,
                                       TextureCache* cache, std::vector<std::string>& warnings) {
  std::vector<Material> out;
  for (unsigned i = 0; i < scene.mNumMaterials; ++i) {
    const aiMaterial& m = *scene.mMaterials[i];
    Material material;
    aiString name;
    material.name = m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length > 0
                        ? std::string(name.C_Str())
                        : "material " + std::to_string(i);
    material.base_color = base_color(m);
    for (float c : material.base_color)
      if (!std::isfinite(c))
        throw Error(StatusCode::kInvalidArgument, model_path + ": material " + std::to_string(i) +
                                                      " ('" + material.name +
                                                      "'): its base colour is not finite");
    read_texture(scene, m, model_path, cache, warnings, material);
    for (float v : material.uv_transform)
      if (!std::isfinite(v))
        throw Error(StatusCode::kInvalidArgument, model_path + ": material " + std::to_string(i) +
                                                      " ('" + material.name +
                                                      "'): its UV transform is not finite");
    out.push_back(std::move(material));
  }
  return out;
}

}  // namespace topovox::io::detail
