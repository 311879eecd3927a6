// `topovox inspect`: reads a mesh or scene, reports every mesh (report_scene) and prints the
// counts with their examples, as text or as one JSON document.
#include "inspect.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "load_input.h"
#include "topovox/mesh_report.h"
#include "topovox/parse.h"

namespace topovox::cli {

namespace {

using ull = unsigned long long;  // for printf's %llu

constexpr const char* kInspectUsage =
    "usage: topovox inspect MESH [--json] [--examples N] [--threads N] [--memory-budget MIB]\n"
    "                       [--max-tests N]\n";

struct InspectArgs {
  std::string input;
  bool json = false;
  MeshReportOptions options;
};

InspectArgs parse_inspect(const std::vector<std::string>& args) {
  InspectArgs out;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw Error(StatusCode::kInvalidArgument, a + ": needs a value");
      return args[++i];
    };
    if (a == "--json") {
      out.json = true;
    } else if (a == "--examples") {
      out.options.max_examples = size_t(parse_int(a, value(), 0, 100000));
    } else if (a == "--threads") {
      out.options.threads = int(parse_int(a, value(), 0, 1024));
    } else if (a == "--memory-budget") {
      out.options.memory_budget = uint64_t(parse_int(a, value(), 1, int64_t(1) << 30)) << 20;
    } else if (a == "--max-tests") {
      out.options.max_intersection_tests = uint64_t(parse_int(a, value(), 0, int64_t(1) << 62));
    } else if (!a.empty() && a[0] == '-') {
      throw Error(StatusCode::kInvalidArgument, "unknown option '" + a + "'\n" + kInspectUsage);
    } else if (out.input.empty()) {
      out.input = a;
    } else {
      throw Error(StatusCode::kInvalidArgument,
                  "more than one input ('" + out.input + "', '" + a + "')\n" + kInspectUsage);
    }
  }
  if (out.input.empty())
    throw Error(StatusCode::kInvalidArgument, std::string("no input mesh\n") + kInspectUsage);
  return out;
}

// How each count's examples read: faces or the two vertices of an edge.
enum class ExampleKind { kFace, kFacePair, kEdge };

struct CountView {
  const char* key;    // JSON
  const char* label;  // text
  ExampleKind kind;
  const DefectCount* count;
};

std::vector<CountView> count_views(const MeshReport& r) {
  return {
      {"non_finite_faces", "faces with non-finite coordinates", ExampleKind::kFace,
       &r.non_finite_faces},
      {"degenerate_faces", "degenerate (zero-area) faces", ExampleKind::kFace, &r.degenerate_faces},
      {"duplicate_faces", "duplicate faces", ExampleKind::kFacePair, &r.duplicate_faces},
      {"boundary_edges", "boundary edges (one face)", ExampleKind::kEdge, &r.boundary_edges},
      {"non_manifold_edges", "non-manifold edges (3+ faces)", ExampleKind::kEdge,
       &r.non_manifold_edges},
      {"inconsistent_edges", "inconsistently oriented edges", ExampleKind::kEdge,
       &r.inconsistent_edges},
      {"self_intersections", "self-intersecting face pairs", ExampleKind::kFacePair,
       &r.self_intersections}};
}

std::string example_text(const DefectExample& e, ExampleKind kind) {
  char at[128];
  std::snprintf(at, sizeof at, " at (%.9g, %.9g, %.9g)", e.position.x, e.position.y, e.position.z);
  switch (kind) {
    case ExampleKind::kFace:
      return "face " + std::to_string(e.a) + at;
    case ExampleKind::kFacePair:
      return "faces " + std::to_string(e.a) + " and " + std::to_string(e.b) + at;
    case ExampleKind::kEdge:
      break;
  }
  return "edge " + std::to_string(e.a) + "-" + std::to_string(e.b) + at;
}

nlohmann::ordered_json example_json(const DefectExample& e, ExampleKind kind) {
  nlohmann::ordered_json j;
  if (kind == ExampleKind::kFace) j["face"] = e.a;
  if (kind == ExampleKind::kFacePair) j["faces"] = {e.a, e.b};
  if (kind == ExampleKind::kEdge) j["vertices"] = {e.a, e.b};
  j["position"] = {e.position.x, e.position.y, e.position.z};
  return j;
}

nlohmann::ordered_json mesh_json(const MeshReport& r) {
  nlohmann::ordered_json j = {{"name", r.name},
                              {"vertices", r.vertices},
                              {"distinct_positions", r.distinct_positions},
                              {"triangles", r.triangles},
                              {"quads", r.quads},
                              {"shells", r.shells},
                              {"closed_shells", r.closed_shells},
                              {"closed", r.closed},
                              {"consistently_oriented", r.consistently_oriented},
                              {"winding_exact", r.winding_exact},
                              {"unbalanced_edges", r.unbalanced_edges}};
  for (const CountView& v : count_views(r)) {
    nlohmann::ordered_json c = {{"count", v.count->count}, {"examples", nlohmann::json::array()}};
    for (const DefectExample& e : v.count->examples)
      c["examples"].push_back(example_json(e, v.kind));
    j[v.key] = std::move(c);
  }
  j["self_intersections"]["capped"] = r.self_intersections_capped;
  j["self_intersections"]["faces_searched"] = r.faces_searched;
  j["self_intersections"]["exact_tests"] = r.intersection_tests;
  j["advice"] = solid_advice(r);
  return j;
}

void print_mesh(const MeshReport& r) {
  std::printf("%s: %llu vertices (%llu distinct positions), %llu triangles, %llu quads\n",
              r.name.empty() ? "mesh" : r.name.c_str(), ull(r.vertices), ull(r.distinct_positions),
              ull(r.triangles), ull(r.quads));
  std::printf(
      "  shells: %llu (%llu closed); closed: %s, consistently oriented: %s, "
      "unbalanced edges: %llu\n",
      ull(r.shells), ull(r.closed_shells), r.closed ? "yes" : "no",
      r.consistently_oriented ? "yes" : "no", ull(r.unbalanced_edges));
  for (const CountView& v : count_views(r)) {
    std::printf("  %s: %llu", v.label, ull(v.count->count));
    if (v.count == &r.self_intersections)
      std::printf(" (%llu exact tests%s)", ull(r.intersection_tests),
                  r.self_intersections_capped
                      ? (", capped: only faces below " + std::to_string(r.faces_searched) +
                         " searched, the count is a lower bound")
                            .c_str()
                      : "");
    std::printf("\n");
    for (const DefectExample& e : v.count->examples)
      std::printf("    %s\n", example_text(e, v.kind).c_str());
  }
}

// The scene's verdict: the first mesh whose solid is not exact says what to do, else all is well.
std::string scene_advice(const SceneMeshesReport& report) {
  for (const MeshReport& r : report.meshes)
    if (!r.winding_exact)
      return (report.meshes.size() > 1 ? r.name + ": " : std::string()) + solid_advice(r);
  if (report.meshes.empty()) return "no meshes to inspect";
  return report.meshes.size() == 1 ? solid_advice(report.meshes[0])
                                   : "every mesh: " + solid_advice(report.meshes[0]);
}

}  // namespace

int run_inspect(const std::vector<std::string>& args) {
  const InspectArgs parsed = parse_inspect(args);
  // A mesh file keeps its non-finite coordinates, for the report to count (a scene file's are
  // refused by its reader, naming the field).
  const Scene scene = load_input(parsed.input, AttributeSet{}, parsed.options.memory_budget,
                                 /*quiet=*/false, nullptr, nullptr, /*non_finite_positions=*/true);
  const SceneMeshesReport report = report_scene(scene, parsed.options);
  const std::string advice = scene_advice(report);
  if (parsed.json) {
    nlohmann::ordered_json j = {{"input", parsed.input}, {"meshes", nlohmann::json::array()}};
    for (const MeshReport& r : report.meshes) j["meshes"].push_back(mesh_json(r));
    j["other_geometries"] = report.other_geometries;
    j["advice"] = advice;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  for (const MeshReport& r : report.meshes) print_mesh(r);
  if (report.other_geometries)
    std::printf(
        "%llu other geometries (analytic, user primitives, curves, subdivision) not "
        "inspected\n",
        ull(report.other_geometries));
  std::printf("%s\n", advice.c_str());
  return 0;
}

}  // namespace topovox::cli
