// The scene gate's attribute part: materials and inline textures, per-vertex and per-face arrays,
// material indices. Lengths are checked against the geometry before anything is copied.
#include "scene_attributes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>

#include "field_errors.h"
#include "topovox/wire/client_text.h"

namespace topovox::wire {

namespace {

// A repeated field of `per` values per element (vertex, point, primitive): empty or exactly
// `per * elements` long.
Status check_length(int got, uint64_t elements, uint64_t per, const std::string& where,
                    const char* what) {
  if (got == 0 || uint64_t(got) == per * elements) return Status::Ok();
  return invalid(where + ": has " + std::to_string(got) + " values; give 0 or " +
                 std::to_string(per * elements) + " (" + std::to_string(per) + " per " + what +
                 ")");
}

Status check_finite(const google::protobuf::RepeatedField<float>& values,
                    const std::string& where) {
  for (int k = 0; k < values.size(); ++k)
    if (!std::isfinite(values.Get(k)))
      return invalid(where + "[" + std::to_string(k) + "] is not finite");
  return Status::Ok();
}

// The formats an inline texture may be given in (as a file extension, lowercase, no dot).
constexpr std::array<std::string_view, 7> kImageFormats{"png", "jpeg", "jpg", "tga",
                                                        "exr", "tiff", "tif"};

// One inline texture: its format checked, then decoded within `budget_left`, which shrinks by
// what the texture holds.
Status texture_from_proto(const v1::Image& image, const std::string& where,
                          const SceneLimits& limits, uint64_t* budget_left,
                          std::shared_ptr<const Texture>* out) {
  if (std::find(kImageFormats.begin(), kImageFormats.end(), image.format()) == kImageFormats.end())
    return invalid(where + ".format: " + echoed(image.format()) +
                   " is not a known image format (png, jpeg, tga, exr, tiff)");
  if (image.data().empty()) return invalid(where + ".data: is empty");
  // Core statuses have no UNIMPLEMENTED; the message says what the code cannot.
  if (!limits.textures)
    return invalid(where +
                   ": this server does not decode inline textures yet (unimplemented; send the "
                   "material without base_color_texture)");
  std::shared_ptr<const Texture> texture;
  if (Status s = limits.textures->decode(image.data(), image.format(), *budget_left, &texture);
      !s.ok())
    return {s.code(), where + ".data: " + s.message()};
  if (!texture) return {StatusCode::kInternal, where + ": the decoder returned no texture"};
  if (texture->bytes() > *budget_left)
    return {StatusCode::kResourceExhausted, where + ": the decoded image takes " +
                                                mib_text(texture->bytes()) +
                                                ", over what the per-job memory budget leaves (" +
                                                mib_text(*budget_left) + ", --memory-budget-mib)"};
  *budget_left -= texture->bytes();
  *out = std::move(texture);
  return Status::Ok();
}

Status material_from_proto(const v1::Material& m, const std::string& where,
                           const SceneLimits& limits, uint64_t* budget_left, Material* out) {
  Material material;
  material.name = printable(m.name());  // as sent: output metadata may show it
  if (m.base_color_size() != 0 && m.base_color_size() != 4)
    return invalid(where + ".base_color: has " + std::to_string(m.base_color_size()) +
                   " values; give 0 (white) or 4 (linear RGBA)");
  for (int k = 0; k < m.base_color_size(); ++k) {
    const float c = m.base_color(k);
    if (!(c >= 0 && c <= 1))
      return invalid(where + ".base_color[" + std::to_string(k) + "] = " + std::to_string(c) +
                     " is not in [0, 1]");
    material.base_color[size_t(k)] = c;
  }
  if (m.uv_transform_size() != 0 && m.uv_transform_size() != 6)
    return invalid(where + ".uv_transform: has " + std::to_string(m.uv_transform_size()) +
                   " values; give 0 (identity) or 6 (2x3 row-major)");
  if (Status s = check_finite(m.uv_transform(), where + ".uv_transform"); !s.ok()) return s;
  for (int k = 0; k < m.uv_transform_size(); ++k)
    material.uv_transform[size_t(k)] = m.uv_transform(k);
  if (m.has_base_color_texture())
    if (Status s = texture_from_proto(m.base_color_texture(), where + ".base_color_texture", limits,
                                      budget_left, &material.base_color_texture);
        !s.ok())
      return s;
  *out = std::move(material);
  return Status::Ok();
}

}  // namespace

Status check_material_index(uint32_t index, size_t materials, const std::string& where) {
  if (index < std::max<size_t>(1, materials)) return Status::Ok();
  return invalid(where + " = " + std::to_string(index) + " is out of range (" +
                 (materials == 0 ? std::string("the scene has no materials: only 0, the default")
                                 : std::to_string(materials) + " materials") +
                 ")");
}

Status check_material_indices(const v1::Scene& scene) {
  const size_t n = size_t(scene.materials_size());
  if (n > kMaxMaterials)
    return {StatusCode::kResourceExhausted, "scene.materials: " + std::to_string(n) +
                                                " materials exceed the limit of " +
                                                std::to_string(kMaxMaterials)};
  for (int i = 0; i < scene.meshes_size(); ++i) {
    const v1::TriangleMesh& m = scene.meshes(i);
    const std::string where = field("scene.meshes", size_t(i));
    if (Status s = check_material_index(m.material(), n, where + ".material"); !s.ok()) return s;
    for (int k = 0; k < m.face_materials_size(); ++k)
      if (Status s = check_material_index(m.face_materials(k), n,
                                          field((where + ".face_materials").c_str(), size_t(k)));
          !s.ok())
        return s;
  }
  auto each = [&](const auto& messages, const char* name) {
    for (int i = 0; i < messages.size(); ++i)
      if (Status s = check_material_index(messages.Get(i).material(), n,
                                          field(name, size_t(i)) + ".material");
          !s.ok())
        return s;
    return Status::Ok();
  };
  for (Status s : {each(scene.analytic(), "scene.analytic"), each(scene.curves(), "scene.curves"),
                   each(scene.subdivision_surfaces(), "scene.subdivision_surfaces"),
                   each(scene.instances(), "scene.instances")})
    if (!s.ok()) return s;
  return Status::Ok();
}

Status mesh_attributes_from_proto(const v1::TriangleMesh& m, const std::string& where, Mesh* out) {
  const uint64_t vertices = uint64_t(m.positions_size() / 3);
  const uint64_t primitives = uint64_t(m.triangles_size() / 3) + uint64_t(m.quads_size() / 4);
  if (Status s = check_length(m.uvs_size(), vertices, 2, where + ".uvs", "vertex"); !s.ok())
    return s;
  if (Status s = check_length(m.colors_size(), vertices, 4, where + ".colors", "vertex"); !s.ok())
    return s;
  if (Status s = check_length(m.face_materials_size(), primitives, 1, where + ".face_materials",
                              "triangle or quad");
      !s.ok())
    return s;
  if (Status s = check_finite(m.uvs(), where + ".uvs"); !s.ok()) return s;
  if (Status s = check_finite(m.colors(), where + ".colors"); !s.ok()) return s;
  out->uvs.assign(m.uvs().begin(), m.uvs().end());
  out->colors.assign(m.colors().begin(), m.colors().end());
  out->face_materials.assign(m.face_materials().begin(), m.face_materials().end());
  out->material = m.material();
  return Status::Ok();
}

Status curve_attributes_from_proto(const v1::Curves& c, const std::string& where, Curves* out) {
  if (Status s = check_length(c.colors_size(), uint64_t(c.points_size() / 4), 4, where + ".colors",
                              "control point");
      !s.ok())
    return s;
  if (Status s = check_finite(c.colors(), where + ".colors"); !s.ok()) return s;
  out->colors.assign(c.colors().begin(), c.colors().end());
  out->material = c.material();
  return Status::Ok();
}

uint64_t attribute_message_bytes(const v1::Scene& scene) {
  uint64_t bytes = 0;
  for (const v1::TriangleMesh& m : scene.meshes())
    bytes += 4 * uint64_t(m.uvs_size() + m.colors_size() + m.face_materials_size());
  for (const v1::Curves& c : scene.curves()) bytes += 4 * uint64_t(c.colors_size());
  for (const v1::Material& m : scene.materials())
    bytes += sizeof(Material) + m.name().size();  // a texture: checked when it is decoded
  return bytes;
}

Status materials_from_proto(const v1::Scene& scene, const SceneLimits& limits, uint64_t budget_left,
                            std::vector<Material>* out) {
  out->reserve(size_t(scene.materials_size()));
  for (int i = 0; i < scene.materials_size(); ++i) {
    Material m;
    if (Status s = material_from_proto(scene.materials(i), field("scene.materials", size_t(i)),
                                       limits, &budget_left, &m);
        !s.ok())
      return s;
    out->push_back(std::move(m));
  }
  return Status::Ok();
}

uint64_t materials_bytes(const std::vector<Material>& materials) {
  uint64_t bytes = materials.capacity() * sizeof(Material);
  for (const Material& m : materials) {
    bytes += m.name.capacity() + m.texture_path.capacity();
    if (m.base_color_texture) bytes += m.base_color_texture->bytes();
  }
  return bytes;
}

}  // namespace topovox::wire
