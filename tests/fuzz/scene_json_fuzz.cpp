// Fuzz target of the JSON scene reader (io::parse_scene). Mesh paths resolve in a scratch folder
// holding a small OFF cube and OBJ tetrahedron (the seeds name them), so that meshes, instances
// and subdivision cages from files are reached without reading anything else on the machine.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "topovox/io/scene_io.h"

namespace {

constexpr const char* kCubeOff =
    "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
constexpr const char* kTetraObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";

struct MeshFolder {
  MeshFolder() {
    dir.add_file("cube.off", kCubeOff);
    dir.add_file("tetra.obj", kTetraObj);
  }
  topovox::fuzz::ScratchDir dir;
};

const std::string& mesh_folder() {
  static const MeshFolder folder;
  return folder.dir.path();
}

// Whether some string of the document (as the reader's own JSON parser reads it, escapes
// decoded) has a '/': such a path could leave the scratch folder (an absolute path, "../"), and
// reading files elsewhere is no part of the reader's robustness. Walked without recursion, since
// the document may nest deeply.
bool names_a_path_outside(const std::string& text) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (...) {
    return false;  // not JSON to this parser either: the reader refuses it too
  }
  std::vector<const nlohmann::json*> pending{&root};
  while (!pending.empty()) {
    const nlohmann::json* j = pending.back();
    pending.pop_back();
    if (j->is_string() && j->get_ref<const std::string&>().find('/') != std::string::npos)
      return true;
    if (j->is_structured())
      for (const auto& child : *j) pending.push_back(&child);
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (names_a_path_outside(text)) return 0;
  topovox::fuzz::run_expecting_errors_only([&] {
    const topovox::Scene scene = topovox::io::parse_scene(text, mesh_folder(), "fuzz.json");
    if (const topovox::Status s = topovox::validate(scene); !s.ok())
      topovox::fuzz::finding("parse_scene returned an invalid scene: " + s.message());
  });
  return 0;
}
