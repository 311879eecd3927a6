// The materials of a JSON scene (scene_io.h): the top-level table, integer labels, mesh files'
// own materials, and each geometry's "material" and "color".
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "scene_fields.h"
#include "topovox/io/scene_io.h"
#include "topovox/io/texture_io.h"

namespace topovox::io::scene_input {

class SceneMaterials {
 public:
  SceneMaterials(const Fields& f, const SceneOptions& options, Scene& scene,
                 std::vector<std::string>& warnings);

  // The top level's "materials" table, and the integer labels of "geometry" when there is no
  // table (scanned first, so that labels do not depend on where files' materials land).
  void read_table(const json& root);
  // A mesh file's materials appended to the scene's, its indices moved by the same offset.
  void adopt(MeshImport& file);
  // Geometry `g`'s "material" and "color": the material it takes, if it names one.
  std::optional<uint32_t> of_geometry(const json& g, const std::string& where,
                                      const std::string& name);

  bool attributes() const { return options_.attributes; }
  const ImportOptions& import_options() const { return import_; }
  std::vector<std::string>& warnings() { return warnings_; }

 private:
  Material table_entry(const json& j, const std::string& where);
  std::array<float, 4> color(const json& j, const std::string& where) const;
  uint32_t label(const json& j, const std::string& where) const;
  uint32_t append(Material m);

  const Fields& f_;
  const SceneOptions& options_;
  Scene& scene_;
  std::vector<std::string>& warnings_;
  std::optional<TextureCache> own_cache_;
  ImportOptions import_;
  bool table_ = false;
  size_t table_size_ = 0;
  std::map<std::string, uint32_t> names_;
};

}  // namespace topovox::io::scene_input
