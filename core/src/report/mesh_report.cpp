// report_mesh: welds positions, classifies faces and counts the edge defects and shells that
// decide whether the z-winding solid of a mesh is exact; the self-intersections come from
// self_intersections.cpp.
#include "topovox/mesh_report.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <tuple>

#include "geometry/weld.h"
#include "report/report_faces.h"
#include "topovox/verify.h"

namespace topovox {

namespace report_detail {

namespace {

bool finite_vertex(const Mesh& mesh, size_t v) {
  return std::isfinite(mesh.positions[3 * v]) && std::isfinite(mesh.positions[3 * v + 1]) &&
         std::isfinite(mesh.positions[3 * v + 2]);
}

// The finite vertices welded by position (geometry/weld.h); non-finite ones are kNoVertex.
std::vector<uint32_t> weld_positions(const Mesh& mesh, uint64_t& distinct) {
  const size_t n = mesh.vertex_count();
  std::vector<uint32_t> finite;
  finite.reserve(n);
  for (size_t v = 0; v < n; ++v)
    if (finite_vertex(mesh, v)) finite.push_back(uint32_t(v));
  auto position = [&](uint32_t v) {
    return std::make_tuple(mesh.positions[3 * size_t(v)], mesh.positions[3 * size_t(v) + 1],
                           mesh.positions[3 * size_t(v) + 2]);
  };
  return detail::weld_by_position(std::move(finite), n, position, kNoVertex, &distinct);
}

// Zero area, exactly: the three corners are collinear in every coordinate plane.
bool zero_area(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  using verify_detail::orient2d;
  return orient2d(a.x, a.y, b.x, b.y, c.x, c.y) == 0 &&
         orient2d(a.y, a.z, b.y, b.z, c.y, c.z) == 0 && orient2d(a.z, a.x, b.z, b.x, c.z, c.x) == 0;
}

FaceKind classify_face(const ReportFaces& faces, size_t f) {
  const int n = faces.corner_count(f);
  std::array<uint32_t, 4> c{};
  for (int k = 0; k < n; ++k) {
    c[size_t(k)] = faces.corner(f, k);
    if (c[size_t(k)] == kNoVertex) return FaceKind::kNonFinite;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (c[size_t(i)] == c[size_t(j)]) return FaceKind::kRepeated;
  const Mesh& m = *faces.mesh;
  // A quad is zero-area when both of its triangles (0,1,3) and (2,3,1) are.
  if (n == 3)
    return zero_area(m.vertex(c[0]), m.vertex(c[1]), m.vertex(c[2])) ? FaceKind::kZeroArea
                                                                     : FaceKind::kGood;
  return zero_area(m.vertex(c[0]), m.vertex(c[1]), m.vertex(c[3])) &&
                 zero_area(m.vertex(c[2]), m.vertex(c[3]), m.vertex(c[1]))
             ? FaceKind::kZeroArea
             : FaceKind::kGood;
}

Vec3d midpoint(const Vec3d& a, const Vec3d& b) {
  return {(a.x + b.x) / 2, (a.y + b.y) / 2, (a.z + b.z) / 2};
}

// A directed use of an edge by a face: key = (lower vertex << 32) | higher vertex.
struct HalfEdge {
  uint64_t key;
  uint32_t face;
  bool forward;  // the face goes from the lower vertex to the higher one
};

std::vector<HalfEdge> half_edges(const ReportFaces& faces) {
  std::vector<HalfEdge> edges;
  edges.reserve(3 * faces.mesh->triangle_count() + 4 * faces.mesh->quad_count());
  for (size_t f = 0; f < faces.face_count(); ++f) {
    if (!faces.in_edge_topology(f)) continue;
    const int n = faces.corner_count(f);
    for (int k = 0; k < n; ++k) {
      const uint32_t a = faces.corner(f, k), b = faces.corner(f, (k + 1) % n);
      const uint32_t lo = std::min(a, b), hi = std::max(a, b);
      edges.push_back({uint64_t(lo) << 32 | hi, uint32_t(f), a < b});
    }
  }
  tbb::parallel_sort(edges.begin(), edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  return edges;
}

// Union-find over welded vertices, with path halving.
uint32_t find_root(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

std::vector<uint32_t> shell_roots(const ReportFaces& faces) {
  std::vector<uint32_t> parent(faces.mesh->vertex_count());
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t f = 0; f < faces.face_count(); ++f) {
    if (!faces.in_edge_topology(f)) continue;
    const uint32_t first = find_root(parent, faces.corner(f, 0));
    for (int k = 1; k < faces.corner_count(f); ++k) {
      const uint32_t r = find_root(parent, faces.corner(f, k));
      if (r != first) parent[std::max(r, first)] = std::min(r, first);
    }
  }
  return parent;
}

void count_faces(const ReportFaces& faces, size_t max_examples, MeshReport& report) {
  for (size_t f = 0; f < faces.face_count(); ++f) {
    const uint32_t face = uint32_t(f);
    if (faces.kinds[f] == FaceKind::kNonFinite) {
      note_defect(report.non_finite_faces, max_examples, face, face, Vec3d{});
    } else if (faces.kinds[f] != FaceKind::kGood) {
      note_defect(report.degenerate_faces, max_examples, face, face, faces.centroid(f));
    }
  }
}

// Faces on the same set of positions, whichever their order or orientation.
void count_duplicates(const ReportFaces& faces, size_t max_examples, MeshReport& report) {
  struct Corners {
    std::array<uint32_t, 4> sorted;
    uint32_t face;
  };
  std::vector<Corners> keys;
  keys.reserve(faces.face_count());
  for (size_t f = 0; f < faces.face_count(); ++f) {
    if (!faces.in_edge_topology(f)) continue;
    Corners c{{kNoVertex, kNoVertex, kNoVertex, kNoVertex}, uint32_t(f)};
    for (int k = 0; k < faces.corner_count(f); ++k) c.sorted[size_t(k)] = faces.corner(f, k);
    std::sort(c.sorted.begin(), c.sorted.end());
    keys.push_back(c);
  }
  tbb::parallel_sort(keys.begin(), keys.end(), [](const Corners& x, const Corners& y) {
    return std::tie(x.sorted, x.face) < std::tie(y.sorted, y.face);
  });
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (first face of the run, duplicate)
  for (size_t i = 1, first = 0; i < keys.size(); ++i) {
    if (keys[i].sorted != keys[i - 1].sorted) {
      first = i;
      continue;
    }
    pairs.emplace_back(keys[first].face, keys[i].face);
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) {
    return std::tie(x.second, x.first) < std::tie(y.second, y.first);
  });
  for (const auto& [original, duplicate] : pairs)
    note_defect(report.duplicate_faces, max_examples, original, duplicate,
                faces.centroid(duplicate));
}

void count_edges_and_shells(const ReportFaces& faces, size_t max_examples, MeshReport& report) {
  const std::vector<HalfEdge> edges = half_edges(faces);
  std::vector<uint32_t> roots = shell_roots(faces);
  std::vector<uint8_t> open_shell(roots.size(), 0);
  const Mesh& m = *faces.mesh;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    uint64_t forward = 0;
    for (; j < edges.size() && edges[j].key == edges[i].key; ++j) forward += edges[j].forward;
    const uint64_t uses = j - i;
    const uint32_t lo = uint32_t(edges[i].key >> 32), hi = uint32_t(edges[i].key);
    const Vec3d at = midpoint(m.vertex(lo), m.vertex(hi));
    if (uses == 1) note_defect(report.boundary_edges, max_examples, lo, hi, at);
    if (uses >= 3) note_defect(report.non_manifold_edges, max_examples, lo, hi, at);
    if (uses == 2 && forward != 1) note_defect(report.inconsistent_edges, max_examples, lo, hi, at);
    if (2 * forward != uses) ++report.unbalanced_edges;
    if (uses != 2) open_shell[find_root(roots, lo)] = 1;
    i = j;
  }
  std::vector<uint8_t> is_shell(roots.size(), 0);
  for (size_t f = 0; f < faces.face_count(); ++f)
    if (faces.in_edge_topology(f)) is_shell[find_root(roots, faces.corner(f, 0))] = 1;
  for (size_t v = 0; v < roots.size(); ++v) {
    if (!is_shell[v]) continue;
    ++report.shells;
    if (!open_shell[v]) ++report.closed_shells;
  }
}

// Non-finite coordinates are counted, not refused: validate the rest on a copy that has them
// replaced (only a mesh that has some pays for the copy).
bool all_finite(const Mesh& mesh) {
  return std::all_of(mesh.positions.begin(), mesh.positions.end(),
                     [](float x) { return std::isfinite(x); });
}

// Every non-finite coordinate replaced by 0 (what validate then checks is the rest).
void zero_non_finite(Mesh& mesh) {
  for (float& x : mesh.positions)
    if (!std::isfinite(x)) x = 0;
}

uint64_t report_bytes(const Mesh& mesh) {
  return 250 * (mesh.triangle_count() + 2 * mesh.quad_count()) + 16 * mesh.vertex_count();
}

}  // namespace

Vec3d ReportFaces::centroid(size_t f) const {
  Vec3d c;
  const int n = corner_count(f);
  for (int k = 0; k < n; ++k) {
    const Vec3d p = mesh->vertex(corner(f, k));
    c = {c.x + p.x / n, c.y + p.y / n, c.z + p.z / n};
  }
  return c;
}

ReportFaces prepare_faces(const Mesh& mesh) {
  ReportFaces faces;
  faces.mesh = &mesh;
  faces.weld = weld_positions(mesh, faces.distinct_positions);
  faces.kinds.resize(faces.face_count());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, faces.face_count(), 1024),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t f = r.begin(); f != r.end(); ++f)
                        faces.kinds[f] = classify_face(faces, f);
                    });
  return faces;
}

void note_defect(DefectCount& count, size_t max_examples, uint32_t a, uint32_t b,
                 const Vec3d& position) {
  ++count.count;
  if (count.examples.size() < max_examples) count.examples.push_back({a, b, position});
}

}  // namespace report_detail

using namespace report_detail;

Status validate_for_report(const Mesh& mesh) {
  if (all_finite(mesh)) return validate(mesh);
  Mesh finite = mesh;
  zero_non_finite(finite);
  return validate(finite);
}

MeshReport report_mesh(const Mesh& mesh, const MeshReportOptions& options) {
  throw_if_error(validate_for_report(mesh));
  if (options.threads < 0)
    throw Error(StatusCode::kInvalidArgument,
                "threads = " + std::to_string(options.threads) + " must be >= 0");
  const uint64_t bytes = report_bytes(mesh);
  if (bytes > options.memory_budget)
    throw Error(StatusCode::kResourceExhausted,
                (mesh.name.empty() ? std::string("mesh") : "mesh '" + mesh.name + "'") +
                    ": the report needs about " + mib_text(bytes) + ", over the memory budget of " +
                    mib_text(options.memory_budget));
  MeshReport report;
  report.name = mesh.name;
  report.vertices = mesh.vertex_count();
  report.triangles = mesh.triangle_count();
  report.quads = mesh.quad_count();
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    auto check = [&] {
      if (options.cancel) options.cancel->check();
    };
    check();
    const ReportFaces faces = prepare_faces(mesh);
    report.distinct_positions = faces.distinct_positions;
    count_faces(faces, options.max_examples, report);
    check();
    count_duplicates(faces, options.max_examples, report);
    check();
    count_edges_and_shells(faces, options.max_examples, report);
    check();
    find_self_intersections(faces, options, report);
  });
  report.closed = report.boundary_edges.count == 0 && report.non_manifold_edges.count == 0;
  report.consistently_oriented = report.inconsistent_edges.count == 0;
  report.winding_exact = report.unbalanced_edges == 0 && report.non_finite_faces.count == 0;
  return report;
}

SceneMeshesReport report_scene(const Scene& scene, const MeshReportOptions& options) {
  // validate(Scene), non-finite mesh coordinates allowed as report_mesh allows them: on a copy
  // with them replaced, made only when there are any.
  const auto finite = [](const std::vector<Mesh>& meshes) {
    return std::all_of(meshes.begin(), meshes.end(), [](const Mesh& m) { return all_finite(m); });
  };
  if (finite(scene.meshes) && finite(scene.prototypes)) {
    throw_if_error(validate(scene));
  } else {
    Scene checked = scene;
    for (Mesh& m : checked.meshes) zero_non_finite(m);
    for (Mesh& m : checked.prototypes) zero_non_finite(m);
    throw_if_error(validate(checked));
  }
  SceneMeshesReport out;
  for (const Mesh& mesh : scene_meshes(scene)) out.meshes.push_back(report_mesh(mesh, options));
  out.other_geometries = scene.analytic.size() + scene.primitives.size() + scene.curves.size() +
                         scene.subdivision.size();
  return out;
}

std::string solid_advice(const MeshReport& r) {
  if (r.non_finite_faces.count)
    return "non-finite coordinates: the mesh is refused by voxelize; fix the file";
  if (r.winding_exact) {
    std::string s = r.closed && r.consistently_oriented
                        ? "closed and consistently oriented: the z-winding solid (center, --fill) "
                          "is exact"
                        : "every edge is balanced: the z-winding solid (center, --fill) is exact";
    if (r.self_intersections.count)
      s += "; it self-intersects, so overlapping parts count by non-zero winding";
    return s;
  }
  if (r.boundary_edges.count)
    return "open mesh (" + std::to_string(r.boundary_edges.count) +
           " boundary edges): solids from z-winding may streak; use --inside generalized";
  if (r.inconsistent_edges.count)
    return "inconsistently oriented faces (" + std::to_string(r.inconsistent_edges.count) +
           " edges): the z-winding solid has holes where they flip; use --inside generalized";
  return "non-manifold edges (" + std::to_string(r.non_manifold_edges.count) +
         "): the z-winding solid may streak; use --inside generalized";
}

}  // namespace topovox
