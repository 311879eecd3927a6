// SceneMaterials (scene_materials.h): the scene's material table and labels, each checked and
// range-checked before it is stored, and the materials of files and colours appended after them.
#include "scene_materials.h"

#include <algorithm>

namespace topovox::io::scene_input {

namespace {

constexpr uint64_t kMaxLabels = 65536;

}  // namespace

SceneMaterials::SceneMaterials(const Fields& f, const SceneOptions& options, Scene& scene,
                               std::vector<std::string>& warnings)
    : f_(f), options_(options), scene_(scene), warnings_(warnings), import_(options.import) {
  if (options.attributes && import_.textures && !import_.texture_cache)
    import_.texture_cache = &own_cache_.emplace(import_.texture_budget);
}

std::array<float, 4> SceneMaterials::color(const json& j, const std::string& where) const {
  if (!j.is_array() || (j.size() != 3 && j.size() != 4))
    f_.fail(where, "must be [r, g, b] or [r, g, b, a] (sRGB 0..1, alpha linear)");
  std::array<float, 4> c{1, 1, 1, 1};
  for (size_t k = 0; k < j.size(); ++k) {
    const std::string cw = where + "[" + std::to_string(k) + "]";
    const double v = f_.number(j[k], cw);
    if (v < 0 || v > 1) f_.fail(cw, "must be in [0, 1]");
    c[k] = k < 3 ? srgb_to_linear(float(v)) : float(v);
  }
  return c;
}

Material SceneMaterials::table_entry(const json& j, const std::string& where) {
  if (!j.is_object()) f_.fail(where, "must be an object");
  f_.check_keys(j, {"name", "color", "texture", "uv_transform"}, where);
  Material m;
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty())
      f_.fail(where + ".name", "must be a non-empty string");
    m.name = j["name"].get<std::string>();
  }
  if (j.contains("color")) m.base_color = color(j["color"], where + ".color");
  if (j.contains("uv_transform")) {
    const json& t = j["uv_transform"];
    if (!t.is_array() || t.size() != 6)
      f_.fail(where + ".uv_transform", "must be 6 numbers (a row-major 2x3 matrix)");
    for (size_t k = 0; k < 6; ++k)
      m.uv_transform[k] = f_.single(t[k], where + ".uv_transform[" + std::to_string(k) + "]");
  }
  if (j.contains("texture")) {
    if (!j["texture"].is_string() || j["texture"].get<std::string>().empty())
      f_.fail(where + ".texture", "must be an image path");
    m.texture_path = f_.relative_to_scene(j["texture"].get<std::string>());
    if (options_.attributes && import_.texture_cache) {
      std::vector<std::string> found;
      m.base_color_texture = import_.texture_cache->file(m.texture_path, found);
      for (const std::string& w : found)
        warnings_.push_back(f_.what() + ": " + where + ".texture: " + w);
    }
  }
  return m;
}

uint32_t SceneMaterials::label(const json& j, const std::string& where) const {
  if (!j.is_number_integer() || j < 0 || j >= kMaxLabels)
    f_.fail(where, "must be a material label in [0, " + std::to_string(kMaxLabels - 1) +
                       "] or a name of the scene's \"materials\"");
  return j.get<uint32_t>();
}

void SceneMaterials::read_table(const json& root) {
  if (root.contains("materials")) {
    const json& list = root["materials"];
    if (!list.is_array() || list.empty())
      f_.fail("materials", "must be a non-empty array of materials");
    table_ = true;
    table_size_ = list.size();
    for (size_t k = 0; k < list.size(); ++k) {
      const std::string where = "materials[" + std::to_string(k) + "]";
      Material m = table_entry(list[k], where);
      if (!m.name.empty() && !names_.emplace(m.name, uint32_t(k)).second)
        f_.fail(where + ".name", "'" + m.name + "' names an earlier material too");
      if (m.name.empty()) m.name = std::to_string(k);
      scene_.materials.push_back(std::move(m));
    }
    return;
  }
  // No table: integer labels are materials of their own, 0 up to the largest used.
  const json& list = root["geometry"];
  uint32_t largest = 0;
  bool any = false;
  for (size_t i = 0; i < list.size(); ++i)
    if (list[i].is_object() && list[i].contains("material")) {
      const json& m = list[i]["material"];
      const std::string where = "geometry[" + std::to_string(i) + "].material";
      if (m.is_string())
        f_.fail(where,
                "names '" + m.get<std::string>() + "', but the scene has no \"materials\" table");
      largest = std::max(largest, label(m, where));
      any = true;
    }
  if (any)
    for (uint32_t k = 0; k <= largest; ++k) {
      Material m;
      m.name = std::to_string(k);
      append(std::move(m));
    }
}

uint32_t SceneMaterials::append(Material m) {
  if (scene_.materials.empty() && !table_) {  // material 0 is what geometry without one takes
    Material fallback;
    fallback.name = "default";
    scene_.materials.push_back(fallback);
    if (m.name == "0") return 0;  // the first integer label is the default itself
  }
  scene_.materials.push_back(std::move(m));
  return uint32_t(scene_.materials.size() - 1);
}

void SceneMaterials::adopt(MeshImport& file) {
  if (file.materials.empty()) return;
  uint32_t offset = 0;
  for (size_t k = 0; k < file.materials.size(); ++k) {
    const uint32_t at = append(std::move(file.materials[k]));
    if (k == 0) offset = at;
  }
  file.mesh.material += offset;
  for (uint32_t& m : file.mesh.face_materials) m += offset;
}

std::optional<uint32_t> SceneMaterials::of_geometry(const json& g, const std::string& where,
                                                    const std::string& name) {
  std::optional<uint32_t> id;
  if (g.contains("material")) {
    const json& m = g["material"];
    const std::string mw = where + ".material";
    if (m.is_string()) {
      const auto it = names_.find(m.get<std::string>());
      if (it == names_.end()) {
        std::string list;
        for (const auto& [n, k] : names_) list += (list.empty() ? "" : ", ") + n;
        f_.fail(mw, "'" + m.get<std::string>() + "' is not one of the scene's materials (" +
                        (list.empty() ? "none named" : list) + ")");
      }
      id = it->second;
    } else {
      id = label(m, mw);  // without a table, read_table made labels 0..largest at 0..largest
      if (table_ && *id >= table_size_)
        f_.fail(mw, std::to_string(*id) + " is not below the " + std::to_string(table_size_) +
                        " entries of the scene's \"materials\"");
    }
  }
  if (g.contains("color")) {
    Material m = id ? scene_.materials[*id] : Material{};
    m.base_color = color(g["color"], where + ".color");
    m.name = name;
    id = append(std::move(m));
  }
  return id;
}

}  // namespace topovox::io::scene_input
