// The CLI's one way to read its input, local and remote alike: a .json scene with every kind of
// geometry, else one mesh file; with attributes asked for, their UVs, colours and materials too.
#pragma once

#include <cstdint>
#include <string>

#include "topovox/attributes.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/scene_io.h"
#include "topovox/scene.h"

namespace topovox::cli {

// Whether `path` names a JSON scene (by its extension), else a mesh file.
inline bool is_scene_path(const std::string& path) {
  return path.size() > 5 && path.ends_with(".json");
}

// Reads `path`. Without attributes: the geometry only (load_scene / load_mesh, as before). With
// attributes: import_mesh's materials, UVs and vertex colours (scenes: SceneOptions::attributes),
// textures decoded only when colour is asked for, once per run, within a quarter of
// `memory_budget` (a texture over it is a warning, and its material keeps its base colour).
// Warnings (missing or broken textures) are printed to stderr unless `quiet`. `stats` (may be
// null) gets the triangle count and, for meshes, the import statistics. `file_options` (may be
// null) gets a scene file's "options" (none for a mesh file). `non_finite_positions`: a mesh
// file's NaN and infinite coordinates are kept (topovox inspect counts them), not refused.
Scene load_input(const std::string& path, const AttributeSet& attributes, uint64_t memory_budget,
                 bool quiet, io::ImportStats* stats, io::SceneFileOptions* file_options = nullptr,
                 bool non_finite_positions = false);

}  // namespace topovox::cli
