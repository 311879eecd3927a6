// report_mesh / report_scene: every count on meshes whose answer is known by construction, the
// real test meshes, random damage with a known effect, and the same report for any thread count.
#include "topovox/mesh_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"

namespace topovox {
namespace {

using test::make_box;

void add_vertex(Mesh& m, double x, double y, double z) {
  m.positions.insert(m.positions.end(), {float(x), float(y), float(z)});
}

Mesh triangles(const std::vector<std::array<Vec3d, 3>>& tris) {
  Mesh m;
  m.name = "soup";
  for (const auto& t : tris) {
    for (const Vec3d& p : t) add_vertex(m, p.x, p.y, p.z);
    const uint32_t base = uint32_t(m.vertex_count() - 3);
    m.triangles.insert(m.triangles.end(), {base, base + 1, base + 2});
  }
  return m;
}

Mesh without_triangles(const Mesh& m, const std::set<size_t>& drop) {
  Mesh out = m;
  out.triangles.clear();
  for (size_t t = 0; t < m.triangle_count(); ++t)
    if (!drop.count(t))
      out.triangles.insert(out.triangles.end(), m.triangles.begin() + long(3 * t),
                           m.triangles.begin() + long(3 * t + 3));
  return out;
}

void flip(Mesh& m, size_t t) {
  std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
}

std::string describe(const DefectCount& d) {
  std::ostringstream s;
  s << d.count;
  for (const DefectExample& e : d.examples)
    s << " (" << e.a << "," << e.b << "@" << e.position.x << "," << e.position.y << ","
      << e.position.z << ")";
  return s.str();
}

// Every field, for comparing reports.
std::string describe(const MeshReport& r) {
  std::ostringstream s;
  s << r.name << " v" << r.vertices << " p" << r.distinct_positions << " t" << r.triangles << " q"
    << r.quads << "\nnonfinite " << describe(r.non_finite_faces) << "\ndegenerate "
    << describe(r.degenerate_faces) << "\nduplicate " << describe(r.duplicate_faces)
    << "\nboundary " << describe(r.boundary_edges) << "\nnonmanifold "
    << describe(r.non_manifold_edges) << "\ninconsistent " << describe(r.inconsistent_edges)
    << "\nunbalanced " << r.unbalanced_edges << " shells " << r.shells << "/" << r.closed_shells
    << " closed " << r.closed << r.consistently_oriented << r.winding_exact << "\nself "
    << describe(r.self_intersections) << " capped " << r.self_intersections_capped << " searched "
    << r.faces_searched << " tests " << r.intersection_tests;
  return s.str();
}

void expect_sound(const MeshReport& r) {
  EXPECT_TRUE(r.closed) << describe(r);
  EXPECT_TRUE(r.consistently_oriented) << describe(r);
  EXPECT_TRUE(r.winding_exact) << describe(r);
  EXPECT_EQ(r.boundary_edges.count, 0u);
  EXPECT_EQ(r.non_manifold_edges.count, 0u);
  EXPECT_EQ(r.unbalanced_edges, 0u);
  EXPECT_EQ(r.shells, r.closed_shells);
}

TEST(MeshReport, ACubeIsClosedOrientedAndFreeOfIntersections) {
  const MeshReport r = report_mesh(make_box({0, 0, 0}, {1, 1, 1}));
  expect_sound(r);
  EXPECT_EQ(r.triangles, 12u);
  EXPECT_EQ(r.distinct_positions, 8u);
  EXPECT_EQ(r.shells, 1u);
  EXPECT_EQ(r.closed_shells, 1u);
  EXPECT_EQ(r.degenerate_faces.count, 0u);
  EXPECT_EQ(r.duplicate_faces.count, 0u);
  EXPECT_EQ(r.inconsistent_edges.count, 0u);
  // Neighbouring faces share edges and corners: none of that is an intersection.
  EXPECT_EQ(r.self_intersections.count, 0u);
  EXPECT_GT(r.intersection_tests, 0u);
  EXPECT_FALSE(r.self_intersections_capped);
  EXPECT_EQ(r.faces_searched, 12u);
  EXPECT_NE(solid_advice(r).find("exact"), std::string::npos);
}

TEST(MeshReport, ACubeWithoutOneFaceHasFourBoundaryEdges) {
  const MeshReport r = report_mesh(without_triangles(make_box({0, 0, 0}, {1, 1, 1}), {0, 1}));
  EXPECT_EQ(r.boundary_edges.count, 4u) << describe(r);
  EXPECT_EQ(r.unbalanced_edges, 4u);
  EXPECT_FALSE(r.closed);
  EXPECT_FALSE(r.winding_exact);
  EXPECT_TRUE(r.consistently_oriented);
  EXPECT_EQ(r.shells, 1u);
  EXPECT_EQ(r.closed_shells, 0u);
  ASSERT_EQ(r.boundary_edges.examples.size(), 4u);
  // The removed face is z = 0 (vertices 0..3): every boundary edge lies there.
  for (const DefectExample& e : r.boundary_edges.examples) {
    EXPECT_LT(e.a, e.b);
    EXPECT_LT(e.b, 4u);
    EXPECT_EQ(e.position.z, 0.0);
  }
  EXPECT_NE(solid_advice(r).find("--inside generalized"), std::string::npos);
}

TEST(MeshReport, AFlippedFaceMakesThreeInconsistentEdges) {
  Mesh cube = make_box({0, 0, 0}, {1, 1, 1});
  flip(cube, 5);
  const MeshReport r = report_mesh(cube);
  EXPECT_EQ(r.inconsistent_edges.count, 3u) << describe(r);
  EXPECT_EQ(r.unbalanced_edges, 3u);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.consistently_oriented);
  EXPECT_FALSE(r.winding_exact);
  EXPECT_EQ(r.boundary_edges.count, 0u);
  EXPECT_NE(solid_advice(r).find("--inside generalized"), std::string::npos);
}

TEST(MeshReport, ThreeTrianglesOnOneEdgeMakeOneNonManifoldEdge) {
  const Mesh fan = triangles({{{{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}}},
                              {{{1, 0, 0}, {0, 0, 0}, {0.5, 0, 1}}},
                              {{{0, 0, 0}, {1, 0, 0}, {0.5, -1, -1}}}});
  const MeshReport r = report_mesh(fan);
  EXPECT_EQ(r.non_manifold_edges.count, 1u) << describe(r);
  ASSERT_EQ(r.non_manifold_edges.examples.size(), 1u);
  EXPECT_EQ(r.non_manifold_edges.examples[0].position.x, 0.5);
  EXPECT_EQ(r.boundary_edges.count, 6u);
  EXPECT_EQ(r.shells, 1u);
  EXPECT_EQ(r.self_intersections.count, 0u);
  EXPECT_FALSE(r.closed);
}

TEST(MeshReport, TwoCrossingTrianglesAreOneIntersectingPair) {
  const MeshReport r = report_mesh(
      triangles({{{{0, 0, 0}, {2, 0, 0}, {1, 2, 0}}}, {{{1, 0.5, -1}, {1, 0.5, 1}, {1.2, 3, 0}}}}));
  EXPECT_EQ(r.self_intersections.count, 1u) << describe(r);
  ASSERT_EQ(r.self_intersections.examples.size(), 1u);
  EXPECT_EQ(r.self_intersections.examples[0].a, 0u);
  EXPECT_EQ(r.self_intersections.examples[0].b, 1u);
  EXPECT_EQ(r.shells, 2u);
}

TEST(MeshReport, TrianglesSharingAnEdgeOrCornerMeetOnlyThereUnlessTheyOverlap) {
  // Coplanar on opposite sides of the shared edge, and folded: they meet only in the edge.
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
                                   {{{1, 0, 0}, {0, 0, 0}, {0, -1, 0}}}}))
                .self_intersections.count,
            0u);
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
                                   {{{1, 0, 0}, {0, 0, 0}, {0, 1, 1}}}}))
                .self_intersections.count,
            0u);
  // Folded flat onto each other: coplanar on the same side.
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
                                   {{{1, 0, 0}, {0, 0, 0}, {0.5, 2, 0}}}}))
                .self_intersections.count,
            1u);
  // A shared corner only, apart elsewhere; then the second one pierced by the first's edge.
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
                                   {{{0, 0, 0}, {-1, 0, 1}, {0, -1, 1}}}}))
                .self_intersections.count,
            0u);
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}},
                                   {{{0, 0, 0}, {1, 1, -1}, {1, 1, 1}}}}))
                .self_intersections.count,
            1u);
  // A shared corner, coplanar, the second's edge along the first's: they overlap on a segment.
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}},
                                   {{{0, 0, 0}, {1, 0, 0}, {1, -1, 0}}}}))
                .self_intersections.count,
            1u);
  // A corner of one exactly on the other's face (a touch, not at a shared vertex).
  EXPECT_EQ(report_mesh(triangles({{{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}},
                                   {{{0.5, 0.5, 0}, {1, 1, 1}, {0, 1, 1}}}}))
                .self_intersections.count,
            1u);
}

// Coplanar pairs are settled in one projection: containment, overlap and near misses, with and
// without a shared corner, in a tilted plane (no coordinate plane is the triangles' own).
TEST(MeshReport, CoplanarTrianglesMeetExactlyWhereTheyOverlap) {
  // The plane z = x + 2y: every point (x, y) lifts to (x, y, x + 2y), exact in float here.
  auto lift = [](double x, double y) { return Vec3d{x, y, x + 2 * y}; };
  auto pair_count = [&](std::array<std::array<double, 2>, 3> a,
                        std::array<std::array<double, 2>, 3> b) {
    std::array<Vec3d, 3> ta, tb;
    for (size_t k = 0; k < 3; ++k) ta[k] = lift(a[k][0], a[k][1]), tb[k] = lift(b[k][0], b[k][1]);
    return report_mesh(triangles({ta, tb})).self_intersections.count;
  };
  // Nothing shared: one inside the other; crossing edges; apart although the boxes overlap;
  // touching at one point (a corner on the other's edge).
  EXPECT_EQ(pair_count({{{0, 0}, {8, 0}, {0, 8}}}, {{{1, 1}, {2, 1}, {1, 2}}}), 1u);
  EXPECT_EQ(pair_count({{{1, 1}, {2, 1}, {1, 2}}}, {{{0, 0}, {8, 0}, {0, 8}}}), 1u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {0, 4}}}, {{{1, -1}, {3, 3}, {1, 3}}}), 1u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {0, 4}}}, {{{4, 4}, {1.5, 4}, {4, 1.5}}}), 0u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {0, 4}}}, {{{2, 2}, {4, 4}, {2, 5}}}), 1u);
  // A shared corner: angles apart, angles overlapping, one edge along the other's.
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {4, 1}}}, {{{0, 0}, {1, 4}, {0, 4}}}), 0u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {4, 3}}}, {{{0, 0}, {4, 1}, {1, 4}}}), 1u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {4, 3}}}, {{{0, 0}, {2, 0}, {1, -3}}}), 1u);
  EXPECT_EQ(pair_count({{{0, 0}, {4, 0}, {4, 3}}}, {{{0, 0}, {-4, 0}, {-4, 3}}}), 0u);
}

TEST(MeshReport, DegenerateAndDuplicateFacesAreCountedAndLeftOutOfTheTopology) {
  Mesh m = make_box({0, 0, 0}, {1, 1, 1});
  const uint32_t extra = uint32_t(m.vertex_count());
  add_vertex(m, 0.5, 0, 0);  // on the edge 0-1: a sliver (0, 1, extra)
  m.triangles.insert(m.triangles.end(), {0, 1, extra});
  m.triangles.insert(m.triangles.end(), {2, 2, 3});  // a repeated corner
  m.triangles.insert(m.triangles.end(), {0, 3, 2});  // face 0 (0, 2, 3) again, flipped
  const MeshReport r = report_mesh(m);
  EXPECT_EQ(r.degenerate_faces.count, 2u) << describe(r);
  ASSERT_EQ(r.degenerate_faces.examples.size(), 2u);
  EXPECT_EQ(r.degenerate_faces.examples[0].a, 12u);
  EXPECT_EQ(r.degenerate_faces.examples[1].a, 13u);
  EXPECT_EQ(r.duplicate_faces.count, 1u);
  ASSERT_EQ(r.duplicate_faces.examples.size(), 1u);
  EXPECT_EQ(r.duplicate_faces.examples[0].a, 0u);
  EXPECT_EQ(r.duplicate_faces.examples[0].b, 14u);
  EXPECT_EQ(r.self_intersections.count, 0u);  // the duplicate is its own count
}

TEST(MeshReport, NonFiniteCoordinatesAreCountedNotRefused) {
  Mesh m = make_box({0, 0, 0}, {1, 1, 1});
  m.positions[3 * 7 + 1] = std::numeric_limits<float>::quiet_NaN();  // vertex 7
  const MeshReport r = report_mesh(m);
  EXPECT_EQ(r.non_finite_faces.count, 6u) << describe(r);  // vertex 7 has six triangles
  EXPECT_FALSE(r.winding_exact);
  EXPECT_EQ(r.boundary_edges.count, 6u);  // the hole they leave
  EXPECT_NE(solid_advice(r).find("non-finite"), std::string::npos);
}

TEST(MeshReport, ASoupOfAClosedMeshIsClosedSinceTopologyIsThatOfPositions) {
  const Mesh cube = make_box({0, 0, 0}, {1, 1, 1});
  std::vector<std::array<Vec3d, 3>> tris;
  for (size_t t = 0; t < cube.triangle_count(); ++t)
    tris.push_back({cube.vertex(cube.triangles[3 * t]), cube.vertex(cube.triangles[3 * t + 1]),
                    cube.vertex(cube.triangles[3 * t + 2])});
  const MeshReport r = report_mesh(triangles(tris));
  expect_sound(r);
  EXPECT_EQ(r.vertices, 36u);
  EXPECT_EQ(r.distinct_positions, 8u);
  EXPECT_EQ(r.self_intersections.count, 0u);
}

TEST(MeshReport, AQuadCubeIsClosedAndQuadEdgesAreTheirFourSides) {
  Mesh m = make_box({0, 0, 0}, {1, 1, 1});
  m.quads.clear();
  for (size_t t = 0; t < 12; t += 2)  // make_box splits each side (q0,q1,q2,q3) into two
    m.quads.insert(m.quads.end(), {m.triangles[3 * t], m.triangles[3 * t + 1],
                                   m.triangles[3 * t + 2], m.triangles[3 * t + 5]});
  m.triangles.clear();
  const MeshReport r = report_mesh(m);
  expect_sound(r);
  EXPECT_EQ(r.quads, 6u);
  EXPECT_EQ(r.self_intersections.count, 0u);
  Mesh open = m;
  open.quads.resize(20);
  EXPECT_EQ(report_mesh(open).boundary_edges.count, 4u);
}

TEST(MeshReport, ShellsCountComponentsAndOverlappingShellsIntersect) {
  const Mesh apart = test::merge({make_box({0, 0, 0}, {1, 1, 1}), make_box({2, 0, 0}, {3, 1, 1})});
  MeshReport r = report_mesh(apart);
  expect_sound(r);
  EXPECT_EQ(r.shells, 2u);
  EXPECT_EQ(r.self_intersections.count, 0u);
  const Mesh overlapping =
      test::merge({make_box({0, 0, 0}, {1, 1, 1}), make_box({0.5, 0.6, 0.1}, {1.5, 0.9, 0.4})});
  r = report_mesh(overlapping);
  expect_sound(r);  // overlapping shells still bound a winding solid
  EXPECT_EQ(r.shells, 2u);
  // The small box's four long sides (8 triangles, each spanning x in [0.5, 1.5]) pierce the
  // cube's x = 1 side where y > z: its triangle (1, 3, 7) only, not its partner across y = z.
  EXPECT_EQ(r.self_intersections.count, 8u) << describe(r);
  for (const DefectExample& e : r.self_intersections.examples) EXPECT_EQ(e.a, 10u);
  EXPECT_NE(solid_advice(r).find("self-intersects"), std::string::npos);
}

// Random damage to a closed sphere whose effect is known: removing triangles that share no
// corner opens 3 boundary edges each; flipping them makes 3 inconsistent edges each.
TEST(MeshReport, RandomDamageHasItsKnownCounts) {
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 32, 16);
  expect_sound(report_mesh(sphere));
  std::mt19937 rng(16);
  for (int round = 0; round < 5; ++round) {
    std::set<size_t> chosen;
    std::set<uint32_t> used;
    std::uniform_int_distribution<size_t> pick(0, sphere.triangle_count() - 1);
    for (int tries = 0; tries < 200 && chosen.size() < 12; ++tries) {
      const size_t t = pick(rng);
      bool apart = true;
      for (int k = 0; k < 3; ++k) apart = apart && !used.count(sphere.triangles[3 * t + size_t(k)]);
      if (!apart) continue;
      chosen.insert(t);
      for (int k = 0; k < 3; ++k) used.insert(sphere.triangles[3 * t + size_t(k)]);
    }
    const MeshReport holed = report_mesh(without_triangles(sphere, chosen));
    EXPECT_EQ(holed.boundary_edges.count, 3 * chosen.size()) << describe(holed);
    EXPECT_EQ(holed.closed_shells, 0u);
    Mesh flipped = sphere;
    for (size_t t : chosen) flip(flipped, t);
    const MeshReport f = report_mesh(flipped);
    EXPECT_EQ(f.inconsistent_edges.count, 3 * chosen.size()) << describe(f);
    EXPECT_EQ(f.boundary_edges.count, 0u);
  }
}

// The order of the faces does not change what intersects: the pairs map through the permutation.
TEST(MeshReport, IntersectingPairsDoNotDependOnFaceOrder) {
  const Mesh two = test::merge(
      {test::make_sphere(1, {0, 0, 0}, 24, 12), test::make_sphere(1, {0.7, 0.3, 0.1}, 24, 12)});
  MeshReportOptions options;
  options.max_examples = 1000000;
  const MeshReport r = report_mesh(two, options);
  ASSERT_GT(r.self_intersections.count, 0u);
  std::vector<size_t> order(two.triangle_count());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(3));
  Mesh shuffled = two;
  std::vector<size_t> new_index(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    new_index[order[i]] = i;
    for (size_t k = 0; k < 3; ++k) shuffled.triangles[3 * i + k] = two.triangles[3 * order[i] + k];
  }
  const MeshReport s = report_mesh(shuffled, options);
  std::set<std::pair<size_t, size_t>> expected, got;
  for (const DefectExample& e : r.self_intersections.examples)
    expected.insert(std::minmax(new_index[e.a], new_index[e.b]));
  for (const DefectExample& e : s.self_intersections.examples) got.insert({e.a, e.b});
  EXPECT_EQ(got, expected);
  EXPECT_EQ(s.self_intersections.count, r.self_intersections.count);
}

// The BVH misses no candidate: the exact tests made are exactly the pairs of different faces whose
// closed bounding boxes overlap, counted here by brute force (random poses, so float rounding of
// the Embree query does not line up with the mesh).
TEST(MeshReport, TheSearchTestsEveryPairOfOverlappingBoxes) {
  std::mt19937 rng(7);
  for (int round = 0; round < 3; ++round) {
    Mesh a = test::make_sphere(1, {0, 0, 0}, 16, 8),
         b = test::make_torus(1, 0.3, {0.5, 0, 0}, 16, 8);
    test::random_pose(a, rng);
    test::random_pose(b, rng);
    const Mesh two = test::merge({a, b});
    const MeshReport r = report_mesh(two);
    ASSERT_EQ(r.degenerate_faces.count, 0u);
    std::vector<Box3d> boxes(two.triangle_count());
    for (size_t t = 0; t < boxes.size(); ++t)
      for (size_t k = 0; k < 3; ++k) boxes[t].extend(two.vertex(two.triangles[3 * t + k]));
    uint64_t overlapping = 0;
    for (size_t i = 0; i < boxes.size(); ++i)
      for (size_t j = i + 1; j < boxes.size(); ++j) {
        bool overlap = true;
        for (int c = 0; c < 3; ++c)
          overlap = overlap && boxes[i].lo[c] <= boxes[j].hi[c] && boxes[j].lo[c] <= boxes[i].hi[c];
        overlapping += overlap;
      }
    EXPECT_EQ(r.intersection_tests, overlapping);
    EXPECT_GT(r.self_intersections.count, 0u);
  }
}

TEST(MeshReport, TheRealTestMeshesAreClosedAndOriented) {
  // The sanitizer build checks the two smaller ones (test::sweep).
  for (const char* name : test::sweep({"fandisk", "femur", "bunny00", "elephant"}, 2)) {
    const MeshReport r = report_mesh(test::load_cgal_mesh(name));
    SCOPED_TRACE(name);
    expect_sound(r);
    EXPECT_EQ(r.degenerate_faces.count, 0u) << describe(r);
    EXPECT_EQ(r.duplicate_faces.count, 0u);
    EXPECT_EQ(r.shells, 1u);
    EXPECT_FALSE(r.self_intersections_capped);
    EXPECT_EQ(r.self_intersections.count, 0u) << describe(r);
  }
}

MeshReport report_with_threads(const Mesh& mesh, int threads, uint64_t max_tests) {
  MeshReportOptions options;
  options.threads = threads;
  options.max_intersection_tests = max_tests;
  return report_mesh(mesh, options);
}

TEST(MeshReport, TheReportIsTheSameForOneAndTwoThreadsEvenWhenCapped) {
  // Damage: faces flipped and removed, and a moved copy that intersects the original; more faces
  // than one chunk of the intersection search (4096), so that the cap stops it part way.
  Mesh sphere = test::make_sphere(1, {0, 0, 0}, 72, 36);
  for (size_t t = 0; t < sphere.triangle_count(); t += 97) flip(sphere, t);
  Mesh copy = sphere;
  for (size_t i = 0; i < copy.positions.size(); i += 3) copy.positions[i] += 0.3f;
  const Mesh damaged = test::merge({without_triangles(sphere, {5, 500, 5000}), copy});
  const MeshReport a = report_with_threads(damaged, 1, uint64_t{1} << 27);
  EXPECT_EQ(describe(a), describe(report_with_threads(damaged, 2, uint64_t{1} << 27)));
  EXPECT_GT(a.self_intersections.count, 0u);
  EXPECT_EQ(a.boundary_edges.count, 9u);
  const MeshReport capped = report_with_threads(damaged, 1, 1000);
  EXPECT_TRUE(capped.self_intersections_capped);
  EXPECT_LT(capped.faces_searched, damaged.triangle_count());
  EXPECT_LE(capped.self_intersections.count, a.self_intersections.count);
  EXPECT_EQ(describe(capped), describe(report_with_threads(damaged, 2, 1000)));
  // A real mesh with damage, whole (the sanitizer build takes a smaller one).
  Mesh bunny = test::load_cgal_mesh(test::kSanitizedBuild ? "femur" : "bunny00");
  for (size_t t = 0; t < bunny.triangle_count(); t += 997) flip(bunny, t);
  EXPECT_EQ(describe(report_with_threads(bunny, 1, uint64_t{1} << 27)),
            describe(report_with_threads(bunny, 2, uint64_t{1} << 27)));
}

TEST(MeshReport, ScenesReportEveryMeshAndInstanceAsPlaced) {
  Scene scene;
  scene.meshes.push_back(make_box({0, 0, 0}, {1, 1, 1}));
  Mesh open = make_box({0, 0, 0}, {1, 1, 1});
  open.name = "open";
  scene.prototypes.push_back(without_triangles(open, {0, 1}));
  Instance mirrored;
  mirrored.transform = Affine::scaling({-1, 2, 1});
  scene.instances.push_back(mirrored);
  scene.analytic.push_back(Analytic{});
  const SceneMeshesReport r = report_scene(scene);
  ASSERT_EQ(r.meshes.size(), 2u);
  expect_sound(r.meshes[0]);
  EXPECT_EQ(r.meshes[1].name, "open #0");
  EXPECT_EQ(r.meshes[1].boundary_edges.count, 4u);
  ASSERT_FALSE(r.meshes[1].boundary_edges.examples.empty());
  EXPECT_LE(r.meshes[1].boundary_edges.examples[0].position.x, 0.0);  // placed: x mirrored
  EXPECT_EQ(r.other_geometries, 1u);
}

TEST(MeshReport, BadInputLimitsAndCancellationAreErrors) {
  Mesh bad = make_box({0, 0, 0}, {1, 1, 1});
  bad.triangles[4] = 99;
  try {
    report_mesh(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("triangles[4]"), std::string::npos);
  }
  MeshReportOptions small;
  small.memory_budget = 1000;
  try {
    report_mesh(make_box({0, 0, 0}, {1, 1, 1}), small);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
  }
  CancelToken cancel;
  cancel.cancel();
  MeshReportOptions cancelled;
  cancelled.cancel = &cancel;
  try {
    report_mesh(make_box({0, 0, 0}, {1, 1, 1}), cancelled);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled);
  }
}

}  // namespace
}  // namespace topovox
