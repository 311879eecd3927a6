// The JSON scene description (`topovox voxelize scene.json`): meshes from files and analytic
// primitives, each with a transform. The format is documented in README.md (Scenes).
#pragma once

#include <string>

#include "topovox/scene.h"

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

}  // namespace topovox::io
