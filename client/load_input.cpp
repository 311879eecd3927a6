#include "load_input.h"

#include <cstdio>
#include <utility>

#include "topovox/io/scene_io.h"

namespace topovox::cli {

namespace {

void print_warnings(const std::vector<std::string>& warnings, bool quiet) {
  if (quiet) return;
  for (const std::string& w : warnings) std::fprintf(stderr, "topovox: warning: %s\n", w.c_str());
}

}  // namespace

Scene load_input(const std::string& path, const AttributeSet& attributes, uint64_t memory_budget,
                 bool quiet, io::ImportStats* stats, io::SceneFileOptions* file_options,
                 bool non_finite_positions) {
  io::ImportStats ignored;
  io::ImportStats& st = stats ? *stats : ignored;
  const bool is_scene = is_scene_path(path);
  Scene scene;
  io::ImportOptions import;
  import.textures = attributes.color;
  import.texture_budget = memory_budget / 4;
  import.non_finite_positions = non_finite_positions;
  if (is_scene) {
    // Without attributes: the geometry only (SceneOptions' default), as before.
    io::SceneOptions options;
    options.attributes = attributes.any();
    options.import = import;
    io::SceneReport report;
    scene = io::load_scene(path, options, &report);
    st.triangles = report.triangles;
    print_warnings(report.warnings, quiet);
    if (file_options) *file_options = report.options;
    return scene;
  }
  if (!attributes.any()) {
    scene.meshes.push_back(io::load_mesh(path, import, &st));
    return scene;
  }
  io::MeshImport m = io::import_mesh(path, import);
  print_warnings(m.warnings, quiet);
  st = m.stats;
  scene.meshes.push_back(std::move(m.mesh));
  scene.materials = std::move(m.materials);
  return scene;
}

}  // namespace topovox::cli
