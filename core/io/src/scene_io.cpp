// The JSON scene reader (nlohmann/json): the top level and the dispatch by geometry type to the
// readers in scene_meshes.cpp and scene_shapes.cpp. Every field is checked against what its
// geometry type takes, so a typo is an error that names it rather than a silently ignored key.
#include "topovox/io/scene_io.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "json_document.h"
#include "scene_fields.h"
#include "scene_materials.h"
#include "scene_readers.h"

namespace topovox::io {
namespace {

using scene_input::Fields;
using scene_input::GeometryEntry;
using scene_input::json;

// geometry[i] by its "type"; returns the triangles it adds.
size_t read_geometry(const Fields& f, const std::string& type, const GeometryEntry& e,
                     Scene& scene) {
  if (type == "mesh") return scene_input::read_mesh(f, e, scene);
  if (type == "instances") return scene_input::read_instances(f, e, scene);
  if (type == "grid") return scene_input::read_grid(f, e, scene);
  if (type == "subdivision") {
    scene_input::read_subdivision(f, e, scene);
  } else if (type == "points") {
    scene_input::read_points(f, e, scene);
  } else if (type == "curves") {
    scene_input::read_curves(f, e, scene);
  } else {
    const auto kind = parse_analytic_kind(type);
    if (!kind)
      f.fail(e.where + ".type",
             "'" + type +
                 "' is not one of mesh, instances, grid, subdivision, curves, points, "
                 "sphere, ellipsoid, box, cylinder, cone, capsule, torus, disc");
    scene_input::read_analytic(f, e, *kind, scene);
  }
  return 0;
}

// The file's "options" object (SceneFileOptions).
SceneFileOptions read_options(const Fields& f, const json& root) {
  SceneFileOptions out;
  if (!root.contains("options")) return out;
  const json& o = root["options"];
  if (!o.is_object()) f.fail("options", "must be an object of voxelize options");
  f.check_keys(o, {"target", "fill", "inside"}, "options");
  auto name = [&](const char* key, const char* choices) {
    const json& v = o[key];
    if (!v.is_string())
      f.fail(std::string("options.") + key, std::string("must be a string: ") + choices);
    return v.get<std::string>();
  };
  if (o.contains("target")) {
    const std::string t = name("target", "a target name from `topovox targets`");
    out.target = parse_target(t);
    if (!out.target)
      f.fail("options.target", "unknown value \"" + t + "\" (see `topovox targets`)");
  }
  if (o.contains("fill")) {
    if (!o["fill"].is_boolean()) f.fail("options.fill", "must be true or false");
    out.fill = o["fill"].get<bool>();
  }
  if (o.contains("inside")) {
    const std::string r = name("inside", "winding, vote, generalized or auto");
    out.inside = parse_inside(r);
    if (!out.inside)
      f.fail("options.inside",
             "unknown value \"" + r + "\" (one of winding, vote, generalized, auto)");
  }
  return out;
}

Scene read_scene(Fields& f, const json& root, const SceneOptions& options, SceneReport* report) {
  if (!root.is_object()) f.fail("top level", "must be an object with a \"geometry\" array");
  f.check_keys(root, {"geometry", "materials", "options"}, "top level");
  const SceneFileOptions file_options = read_options(f, root);
  if (!root.contains("geometry") || !root["geometry"].is_array())
    f.fail("geometry", "must be an array of geometries");
  Scene scene;
  std::vector<std::string> warnings;
  scene_input::SceneMaterials materials(f, options, scene, warnings);
  f.set_materials(&materials);
  materials.read_table(root);
  size_t tris = 0;
  const json& list = root["geometry"];
  for (size_t i = 0; i < list.size(); ++i) {
    const json& g = list[i];
    std::string where = "geometry[" + std::to_string(i) + "]";
    if (!g.is_object()) f.fail(where, "must be an object");
    if (g.contains("name") && g["name"].is_string())
      where += " ('" + g["name"].get<std::string>() + "')";
    if (!g.contains("type") || !g["type"].is_string())
      f.fail(where + ".type", "is required: mesh, instances, or an analytic primitive");
    const std::string type = g["type"].get<std::string>();
    const std::string name =
        g.contains("name") && g["name"].is_string() ? g["name"].get<std::string>() : where;
    tris += read_geometry(f, type, {g, where, name}, scene);
  }
  if (scene.empty()) f.fail("geometry", "the scene has no geometry");
  if (Status st = validate(scene); !st.ok()) throw Error(st.code(), f.what() + ": " + st.message());
  if (report) {
    report->triangles = tris;
    report->warnings = std::move(warnings);
    report->options = file_options;
  }
  return scene;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& base_dir, const std::string& what,
                  const SceneOptions& options, SceneReport* report) {
  json root;
  try {
    root = detail::parse_json_document(text, what);
  } catch (const json::parse_error& e) {
    throw Error(StatusCode::kInvalidArgument,
                what + ": not valid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  }
  Fields fields(what, base_dir);
  return read_scene(fields, root, options, report);
}

Scene parse_scene(const std::string& text, const std::string& base_dir, const std::string& what,
                  size_t* triangles) {
  SceneReport report;
  Scene scene = parse_scene(text, base_dir, what, SceneOptions{}, &report);
  if (triangles) *triangles = report.triangles;
  return scene;
}

Scene load_scene(const std::string& path, size_t* triangles) {
  SceneReport report;
  Scene scene = load_scene(path, SceneOptions{}, &report);
  if (triangles) *triangles = report.triangles;
  return scene;
}

Scene load_scene(const std::string& path, const SceneOptions& options, SceneReport* report) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(StatusCode::kNotFound, path + ": cannot open the scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_scene(ss.str(), dir.empty() ? "." : dir, path, options, report);
}

}  // namespace topovox::io
