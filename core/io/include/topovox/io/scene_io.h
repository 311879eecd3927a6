// The JSON scene description (`topovox voxelize scene.json`): meshes from files and analytic
// primitives, each with a transform. The format is documented in README.md (Scenes).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "topovox/io/mesh_io.h"
#include "topovox/scene.h"
#include "topovox/targets.h"
#include "topovox/voxelize.h"

namespace topovox::io {

// Reads and validates a scene file. Mesh paths are relative to the scene file's folder. Throws
// Error: kNotFound (no such file), kInvalidArgument (malformed JSON, unknown type or field,
// wrong value; the message names the file, the geometry's index and name, and the field).
// `triangles` (optional) receives the number of mesh triangles loaded.
Scene load_scene(const std::string& path, size_t* triangles = nullptr);

// The same, from the text of a scene (mesh paths relative to `base_dir`); `what` names it in
// messages.
Scene parse_scene(const std::string& text, const std::string& base_dir, const std::string& what,
                  size_t* triangles = nullptr);

// Materials in a scene file (read whatever the options):
//  - top level "materials": [{"name", "color", "texture", "uv_transform"}, ...]: entry k is
//    material (label) k; "name" (unique) is what geometry may use instead of k; "color" its base
//    colour; "texture" an image path relative to the scene file; "uv_transform" 6 numbers
//    (row-major 2x3, uv' = M (u, v, 1), v down). Entry 0 is the material of geometry that names
//    none.
//  - per geometry "material": an integer label or a table name. Without a table an integer k is
//    a label of its own (k < 65536; materials 0..k are made, named by their numbers). For a mesh
//    file it replaces the file's own materials; for "instances" it is every instance's override.
//  - per geometry "color": [r, g, b] or [r, g, b, a], each in [0, 1]: r, g, b are sRGB-encoded
//    (what colour pickers and CSS give; converted to linear), a is linear. It makes a material of
//    its own: the geometry's material (or the default) with this base colour.
//  - colours in the table ("color") are sRGB-encoded the same way.
// Unknown names, integers out of range and colours outside [0, 1] are errors naming the field.
// Scene::materials: the table (or the integer labels), then each mesh file's materials in
// geometry order (with `attributes`), then the colour materials; a default material is put at 0
// when the scene has materials but no table.
struct SceneOptions {
  // Mesh files through import_mesh (their UVs, colours, materials and textures), with one
  // texture cache for the whole scene (import.texture_cache, else one of import.texture_budget
  // bytes), and the table's textures decoded. false: mesh files through load_mesh (geometry
  // only), texture paths kept undecoded.
  bool attributes = false;
  ImportOptions import;
};

// The top-level "options" of a scene file: how the scene asks to be voxelized,
//   "options": {"target": "center", "fill": true, "inside": "generalized"}
// (every key optional; "target" a name from `topovox targets`, "fill" a boolean, "inside" one of
// winding, vote, generalized, auto). A caller applies them under its own settings: the CLI's
// flags override the file (cli::apply_scene_options). Unknown keys, wrong types and unknown
// values are errors naming the field ("scene.json: options.inside: unknown value \"x\" ...");
// whether the combination is valid (inside needs the center target or fill) is checked once they
// are applied, by validate(VoxelizeOptions).
struct SceneFileOptions {
  std::optional<Target> target;
  std::optional<bool> fill;
  std::optional<InsideRule> inside;
  bool any() const { return target || fill || inside; }
};

// What reading a scene reports besides errors.
struct SceneReport {
  size_t triangles = 0;
  std::vector<std::string> warnings;  // missing or broken textures, each naming the field
  SceneFileOptions options;           // the file's "options" (read whatever SceneOptions says)
};

Scene load_scene(const std::string& path, const SceneOptions& options,
                 SceneReport* report = nullptr);
Scene parse_scene(const std::string& text, const std::string& base_dir, const std::string& what,
                  const SceneOptions& options, SceneReport* report = nullptr);

}  // namespace topovox::io
