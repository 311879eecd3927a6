// gltf_materials (gltf_parts.h): a glTF file's materials as import_mesh's Materials, read as
// Assimp's glTF2 importer and import_materials.cpp read them, textures through the TextureCache.
#include <cmath>
#include <limits>
#include <optional>

#include "gltf_parts.h"
#include "import_materials.h"
#include "topovox/io/texture_io.h"
#include "topovox/status.h"

namespace topovox::io::detail {

namespace {

using nlohmann::json;

bool listed(const json& doc, const char* list, const char* extension) {
  const auto it = doc.find(list);
  if (it == doc.end() || !it->is_array()) return false;
  for (const json& e : *it)
    if (e.is_string() && e.get<std::string>() == extension) return true;
  return false;
}

// Per image, its number among the embedded ones (data: URIs and buffer views), -1 for files.
std::vector<int64_t> embedded_numbers(const GltfDocument& doc) {
  std::vector<int64_t> out;
  int64_t next = 0;
  for (uint64_t i = 0; i < doc.count("images"); ++i) {
    const json& image = doc.element("images", i, "images");
    const auto uri = image.find("uri");
    const bool embedded =
        uri == image.end() || (uri->is_string() && uri->get<std::string>().rfind("data:", 0) == 0);
    out.push_back(embedded ? next++ : -1);
  }
  return out;
}

// Assimp's format hint from a MIME type: what follows '/', "jpeg" as "jpg", at most 3 letters
// (else none, which import_materials.cpp reads as png).
std::string format_hint(const std::string& mime) {
  const size_t slash = mime.find('/');
  std::string ext = slash == std::string::npos ? "" : mime.substr(slash + 1);
  if (ext == "jpeg") ext = "jpg";
  return ext.empty() || ext.size() > 3 ? "png" : ext;
}

// images[index] into `out`: its path and, with a cache, its texture.
void read_image(const GltfDocument& doc, uint64_t index, int64_t embedded_number,
                const std::string& where, TextureCache* cache, std::vector<std::string>& warnings,
                Material& out) {
  const std::string& path = doc.path();
  const json& image = doc.element("images", index, where);
  const std::string at = "images[" + std::to_string(index) + "]";
  std::string mime;
  if (const auto m = image.find("mimeType"); m != image.end()) {
    if (!m->is_string()) gltf_refuse(path, at + ".mimeType", "must be a string");
    mime = m->get<std::string>();
  }
  const auto uri = image.find("uri");
  if (uri != image.end() && !uri->is_string()) gltf_refuse(path, at + ".uri", "must be a string");
  if (embedded_number < 0) {
    out.texture_path = resolve_texture(gltf_uri_file(path, uri->get<std::string>()), path);
    if (cache) out.base_color_texture = cache->file(out.texture_path, warnings);
    return;
  }
  out.texture_path = path + "*" + std::to_string(embedded_number);  // as Assimp names it
  if (!cache) return;
  if (uri != image.end()) {
    std::string uri_mime;
    const std::vector<uint8_t> bytes =
        gltf_data_uri(path, uri->get<std::string>(), at + ".uri", &uri_mime);
    if (!uri_mime.empty()) mime = uri_mime;  // "data:;base64,..." keeps the image's mimeType
    out.base_color_texture =
        cache->encoded(out.texture_path, bytes.data(), bytes.size(), format_hint(mime), warnings);
  } else {
    const std::span<const uint8_t> bytes =
        doc.buffer_view(gltf_uint(path, image, "bufferView", at), at + ".bufferView");
    out.base_color_texture =
        cache->encoded(out.texture_path, bytes.data(), bytes.size(), format_hint(mime), warnings);
  }
}

// KHR_texture_transform's T(offset) R(rotation) S(scale), row-major 2x3 in glTF's UV space
// (topovox's).
std::array<float, 6> texture_transform(const std::string& path, const json& t,
                                       const std::string& where) {
  if (gltf_uint(path, t, "texCoord", where, 0) != 0)
    throw GltfDecline{where + ".texCoord: another UV set than 0"};
  const std::vector<double> offset = gltf_numbers(path, t, "offset", where, 2, {0, 0});
  const std::vector<double> scale = gltf_numbers(path, t, "scale", where, 2, {1, 1});
  const double r = gltf_number(path, t, "rotation", where, 0);
  const double c = std::cos(r), s = std::sin(r);
  const double m[6] = {c * scale[0],  s * scale[1], offset[0],
                       -s * scale[0], c * scale[1], offset[1]};
  std::array<float, 6> out;
  for (size_t i = 0; i < 6; ++i) {
    if (!(std::fabs(m[i]) <= double(std::numeric_limits<float>::max())))
      gltf_refuse(path, where, "offset, rotation and scale give a transform that is not finite");
    out[i] = float(m[i]);
  }
  return out;
}

// The base colour texture info `info` (at `where`) into `out`. `images` holds each image read so
// far (its path and texture): an image several materials use is decoded once.
void read_base_color_texture(const GltfDocument& doc, const json& info, const std::string& where,
                             const std::vector<int64_t>& embedded, bool transforms,
                             TextureCache* cache, std::vector<std::string>& warnings,
                             std::vector<std::optional<Material>>& images, Material& out) {
  const std::string& path = doc.path();
  if (gltf_uint(path, info, "texCoord", where, 0) != 0)
    throw GltfDecline{where + ".texCoord: another UV set than 0"};
  const uint64_t texture = gltf_uint(path, info, "index", where);
  const json& t = doc.element("textures", texture, where + ".index");
  const std::string at = "textures[" + std::to_string(texture) + "]";
  if (transforms)
    if (const json* ext = gltf_object(path, info, "extensions", where))
      if (const json* tt = gltf_object(path, *ext, "KHR_texture_transform", where + ".extensions"))
        out.uv_transform =
            texture_transform(path, *tt, where + ".extensions.KHR_texture_transform");
  if (!t.contains("source")) return;  // e.g. only an extension's source: no texture, as Assimp
  const uint64_t image = gltf_uint(path, t, "source", at);
  doc.element("images", image, at + ".source");
  std::optional<Material>& read = images[image];
  if (!read)
    read_image(doc, image, embedded[image], at + ".source", cache, warnings, read.emplace());
  out.texture_path = read->texture_path;
  out.base_color_texture = read->base_color_texture;
}

}  // namespace

std::vector<Material> gltf_materials(const GltfDocument& doc, TextureCache* cache,
                                     std::vector<std::string>& warnings) {
  const std::string& path = doc.path();
  const bool transforms = listed(doc.root(), "extensionsUsed", "KHR_texture_transform");
  const std::vector<int64_t> embedded = embedded_numbers(doc);
  std::vector<std::optional<Material>> images(embedded.size());
  const uint64_t n = doc.count("materials");
  std::vector<Material> out(n + 1);
  for (uint64_t i = 0; i < n; ++i) {
    const std::string where = "materials[" + std::to_string(i) + "]";
    const json& m = doc.element("materials", i, where);
    Material& material = out[i];
    material.name = "material " + std::to_string(i);
    if (const auto name = m.find("name"); name != m.end()) {
      if (!name->is_string()) gltf_refuse(path, where + ".name", "must be a string");
      if (!name->get<std::string>().empty()) material.name = name->get<std::string>();
    }
    const json* pbr = gltf_object(path, m, "pbrMetallicRoughness", where);
    if (!pbr) continue;
    const std::string at = where + ".pbrMetallicRoughness";
    const std::vector<double> color =
        gltf_numbers(path, *pbr, "baseColorFactor", at, 4, {1, 1, 1, 1});
    for (size_t c = 0; c < 4; ++c) {
      if (!(std::fabs(color[c]) <= double(std::numeric_limits<float>::max())))
        gltf_refuse(path, at + ".baseColorFactor", "must be finite");
      material.base_color[c] = float(color[c]);
    }
    if (const json* info = gltf_object(path, *pbr, "baseColorTexture", at))
      read_base_color_texture(doc, *info, at + ".baseColorTexture", embedded, transforms, cache,
                              warnings, images, material);
  }
  out[n].name = "material " + std::to_string(n);  // Assimp's default material has no name
  return out;
}

}  // namespace topovox::io::detail
