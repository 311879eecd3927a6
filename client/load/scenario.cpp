// Scenario files of topovox-load (format in `topovox-load --help`).
#include "scenario.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "topovox/io/mesh_io.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/scene.h"

namespace topovox::load {

namespace {

using json = nlohmann::json;

Mesh builtin_mesh(const std::string& name) {
  Mesh m;
  m.name = name;
  if (name == "triangle") {
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0.5f};
    m.triangles = {0, 1, 2};
  } else if (name == "tetrahedron") {
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  } else {
    usage_error("builtin mesh '" + name + "': use triangle or tetrahedron");
  }
  return m;
}

MeshSpec make_mesh(const std::string& name, const Mesh& mesh) {
  MeshSpec s;
  s.name = name;
  s.bytes = wire::scene_to_proto({mesh}).SerializeAsString();
  s.id = wire::content_hash(s.bytes);
  return s;
}

// meshes[i] of a scenario file (`at` names it); paths are relative to the file's folder `dir`.
MeshSpec mesh_from_json(const json& m, const std::string& at, const std::string& dir) {
  if (!m.contains("name") || !m["name"].is_string()) usage_error(at + ".name: required");
  Mesh mesh;
  if (m.contains("builtin")) {
    mesh = builtin_mesh(m["builtin"].get<std::string>());
  } else if (m.contains("path")) {
    std::string p = m["path"].get<std::string>();
    if (!p.empty() && p[0] != '/' && !dir.empty()) p = dir + "/" + p;
    mesh = io::load_mesh(p);
  } else {
    usage_error(at + ": give path or builtin");
  }
  return make_mesh(m["name"].get<std::string>(), mesh);
}

// requests[i] of a scenario file (`at` names it), its mesh one of `meshes`.
Kind kind_from_json(const json& r, size_t i, const std::string& at,
                    const std::vector<MeshSpec>& meshes) {
  Kind k;
  k.name = r.value("name", "request" + std::to_string(i));
  k.mesh = r.value("mesh", meshes[0].name);
  k.mesh_index = meshes.size();
  for (size_t m = 0; m < meshes.size(); ++m)
    if (meshes[m].name == k.mesh) k.mesh_index = m;
  if (k.mesh_index == meshes.size())
    usage_error(at + ".mesh: '" + k.mesh + "' is not one of the meshes");
  k.resolution = r.value("resolution", int64_t{16});
  if (k.resolution < 1 || k.resolution > 16384)
    usage_error(at + ".resolution: must be in [1, 16384]");
  k.target = r.value("target", std::string("crosshair"));
  k.weight = r.value("weight", 1.0);
  if (!(k.weight > 0)) usage_error(at + ".weight: must be > 0");
  k.chunk_bytes = r.value("chunk_bytes", uint32_t{0});
  if (r.contains("region")) {
    const json& b = r["region"];
    if (!b.is_array() || b.size() != 6)
      usage_error(at + ".region: give [lo_x, lo_y, lo_z, hi_x, hi_y, hi_z]");
    for (size_t a = 0; a < 6; ++a) k.region[a] = b[a].get<int64_t>();
    k.has_region = true;
  }
  return k;
}

// The scenario of --mesh, --resolution and --target: one mesh, one kind.
Scenario default_scenario(const Options& o) {
  Scenario sc;
  const Mesh m = o.mesh == "triangle" || o.mesh == "tetrahedron" ? builtin_mesh(o.mesh)
                                                                 : io::load_mesh(o.mesh);
  sc.meshes.push_back(make_mesh("mesh", m));
  Kind k;
  k.name = "default";
  k.mesh = "mesh";
  k.resolution = o.resolution;
  k.target = o.target;
  sc.kinds.push_back(k);
  return sc;
}

}  // namespace

Scenario load_scenario(const Options& o) {
  if (o.scenario.empty()) return default_scenario(o);
  std::ifstream in(o.scenario);
  if (!in) usage_error("--scenario " + o.scenario + ": cannot open");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    usage_error("--scenario " + o.scenario + ": not JSON: " + e.what());
  }
  const std::string f = "--scenario " + o.scenario + ": ";
  auto fraction = [&](const char* key) {
    if (!j.contains(key)) return 0.0;
    if (!j[key].is_number()) usage_error(f + key + " must be a number");
    const double v = j[key].get<double>();
    if (!(v >= 0 && v <= 1)) usage_error(f + key + " must be in [0, 1]");
    return v;
  };
  Scenario sc;
  try {
    if (!j.is_object() || !j.contains("meshes") || !j["meshes"].is_array() || j["meshes"].empty())
      usage_error(f + "meshes: give a non-empty array");
    const std::string dir = std::filesystem::path(o.scenario).parent_path().string();
    for (size_t i = 0; i < j["meshes"].size(); ++i)
      sc.meshes.push_back(
          mesh_from_json(j["meshes"][i], f + "meshes[" + std::to_string(i) + "]", dir));
    if (!j.contains("requests") || !j["requests"].is_array() || j["requests"].empty())
      usage_error(f + "requests: give a non-empty array");
    for (size_t i = 0; i < j["requests"].size(); ++i)
      sc.kinds.push_back(kind_from_json(j["requests"][i], i,
                                        f + "requests[" + std::to_string(i) + "]", sc.meshes));
    sc.invalid = fraction("invalid_fraction");
    sc.cancel = fraction("cancel_fraction");
    sc.slow = fraction("slow_reader_fraction");
    if (sc.invalid + sc.cancel + sc.slow > 1)
      usage_error(f + "invalid_fraction + cancel_fraction + slow_reader_fraction exceeds 1");
    sc.slow_ms = j.value("slow_reader_ms", 2);
    if (sc.slow_ms < 0 || sc.slow_ms > 10000) usage_error(f + "slow_reader_ms: in [0, 10000]");
  } catch (const json::exception& e) {
    usage_error(f + e.what());
  }
  return sc;
}

}  // namespace topovox::load
