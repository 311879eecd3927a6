// Tests of the JSON scene reader (core/io/src/scene_io.cpp): every geometry type read into the
// scene it describes, transforms composed as documented, and malformed input rejected with a
// message naming the geometry and the field.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "scene_refusal.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "topovox/io/scene_io.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using test::expect_refused;
using test::ScratchDir;
using test::write_text;

TEST(Scene, ReadsEveryGeometryType) {
  ScratchDir dir("scene");
  write_text(dir.file("tri.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir.file("scene.json"), R"({"geometry": [
    {"type": "mesh", "name": "tri", "path": "tri.off", "transform": {"translate": [1, 2, 3]}},
    {"type": "instances", "path": "tri.off", "transforms": [{"scale": 2}, {"rotate": [0, 0, 90]}]},
    {"type": "sphere", "radius": 0.5, "center": [1, 1, 1]},
    {"type": "box", "size": [2, 4, 6], "transform": [1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0]},
    {"type": "torus", "major_radius": 1, "minor_radius": 0.25},
    {"type": "disc", "radius": 1, "normal": [0, 0, 2]},
    {"type": "points", "shape": "sphere", "points": [[0, 0, 0, 0.1], [1, 0, 0, 0.2]]},
    {"type": "curves", "basis": "bezier", "points": [0, 0, 0, 0.1, 1, 0, 0, 0.1, 1, 1, 0, 0.1,
                                                     2, 1, 0, 0.1, 3, 1, 0, 0.1, 3, 2, 0, 0.1,
                                                     4, 2, 0, 0.1]},
    {"type": "grid", "width": 3, "height": 2, "positions": [[0, 0, 5], [1, 0, 5], [2, 0, 5],
                                                          [0, 1, 5], [1, 1, 5], [2, 1, 6]]},
    {"type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1]],
     "faces": [[0, 3, 2, 1], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
     "creases": [[0, 1, "inf"]], "corners": [[4, 2.5]], "boundary": "pin-corners"}
  ]})");
  size_t tris = 0;
  const Scene s = io::load_scene(dir.file("scene.json"), &tris);
  ASSERT_EQ(s.meshes.size(), 2u);  // the mesh and the grid; the instances share a prototype
  EXPECT_EQ(s.meshes[1].quads, (std::vector<uint32_t>{0, 1, 4, 3, 1, 2, 5, 4}));
  ASSERT_EQ(s.prototypes.size(), 1u);
  ASSERT_EQ(s.instances.size(), 2u);
  const std::vector<Mesh> expanded = scene_meshes(s);
  ASSERT_EQ(expanded.size(), 4u);
  EXPECT_EQ(tris, 3u + 4u);  // 3 triangles (one mesh, two instances), 2 quads as 4 triangles
  EXPECT_FLOAT_EQ(s.meshes[0].positions[0], 1.0f);  // translated
  EXPECT_FLOAT_EQ(s.meshes[0].positions[2], 3.0f);
  EXPECT_FLOAT_EQ(expanded[2].positions[3], 2.0f);   // scaled: (1, 0, 0) -> (2, 0, 0)
  EXPECT_NEAR(expanded[3].positions[4], 1.0, 1e-6);  // rotated 90 about z: (1, 0, 0) -> (0, 1, 0)
  ASSERT_EQ(s.analytic.size(), 6u);
  EXPECT_EQ(s.analytic[0].kind, Analytic::Kind::kSphere);
  EXPECT_DOUBLE_EQ(s.analytic[0].transform.m[3], 1.0);
  EXPECT_EQ(s.analytic[1].kind, Analytic::Kind::kBox);
  EXPECT_DOUBLE_EQ(s.analytic[1].b, 2.0);  // half of size[1]
  EXPECT_DOUBLE_EQ(s.analytic[1].transform.m[3], 5.0);
  EXPECT_EQ(s.analytic[3].kind, Analytic::Kind::kDisc);
  EXPECT_NEAR(s.analytic[3].transform.m[10], 1.0, 1e-12);  // normal +z kept
  EXPECT_DOUBLE_EQ(s.analytic[5].a, double(0.2f));
  ASSERT_EQ(s.curves.size(), 1u);
  EXPECT_EQ(s.curves[0].segments, (std::vector<uint32_t>{0, 3}));  // a Bezier chain by default
  ASSERT_EQ(s.subdivision.size(), 1u);
  EXPECT_EQ(s.subdivision[0].face_sizes, (std::vector<uint32_t>{4, 3, 3, 3, 3}));
  EXPECT_TRUE(std::isinf(s.subdivision[0].crease_weights[0]));
  EXPECT_FLOAT_EQ(s.subdivision[0].vertex_crease_weights[0], 2.5f);
  EXPECT_EQ(s.subdivision[0].boundary, SubdivisionMesh::Boundary::kPinCorners);
  EXPECT_TRUE(validate(s).ok());
}

TEST(Scene, MalformedScenesNameTheGeometryAndField) {
  ScratchDir dir("scene");
  struct Bad {
    const char* json;
    const char* expect;
  };
  const Bad bad[] = {
      {R"({"geometry": [{"type": "sphere", "radius": -1}]})", "geometry[0].radius"},
      {R"({"geometry": [{"type": "sphere"}]})", "geometry[0].radius: is required"},
      {R"({"geometry": [{"type": "cube"}]})", "'cube' is not one of"},
      {R"({"geometry": [{"name": "a", "type": "sphere", "radius": 1, "colour": 1}]})",
       "geometry[0] ('a').colour: unknown field"},
      {R"({"geometry": [{"type": "sphere", "radius": 1, "center": [0, 0]}]})", "center"},
      {R"({"geometry": [{"type": "torus", "major_radius": 1, "minor_radius": 2}]})", "tube radius"},
      {R"({"geometry": [{"type": "box", "size": [1, 1, 1], "transform": {"scale": 0}}]})",
       "not invertible"},
      {R"({"geometry": [{"type": "curves", "basis": "nurbs", "points": []}]})", "'nurbs'"},
      {R"({"geometry": [{"type": "curves", "points": [0, 0, 0, 1, 1, 1, 1]}]})", "4 numbers"},
      {R"({"geometry": [{"type": "curves", "points": [0, 0, 0, 1], "segments": [5]}]})",
       "segments[0]"},
      {R"({"geometry": [{"type": "mesh", "path": "missing.off"}]})", "missing.off"},
      {R"({"geometry": [{"type": "points", "shape": "disc", "points": [[0, 0, 0, 1]]}]})",
       "normals"},
      {R"({"geometry": []})", "no geometry"},
      {R"({"geometry": [{"type": "grid", "width": 2, "height": 2, "positions": [[0, 0, 0]]}]})",
       "width x height = 4"},
      {R"({"geometry": [{"type": "curves", "shape": "ribbon", "points": [0, 0, 0, 1, 1, 0, 0, 1,
        2, 0, 0, 1, 3, 0, 0, 1]}]})",
       "normals"},
      {R"({"geometry": [{"type": "subdivision", "positions": [[0, 0, 0]], "faces": [[0, 0]]}]})",
       "face_sizes[0]"},
      {R"({"geometry": [{"type": "subdivision", "positions": [[0, 0, 0]], "faces": [[0, 1, 2]]}]})",
       "indices[1]"},
      {R"({"geometry": [{"type": "subdivision", "positions": [], "faces": [], "boundary": "x"}]})",
       "boundary"},
      {R"({"geometry": [)", "not valid JSON"},
      {R"([1, 2])", "top level"},
  };
  for (const Bad& b : bad) {
    write_text(dir.file("bad.json"), b.json);
    try {
      io::load_scene(dir.file("bad.json"));
      ADD_FAILURE() << "accepted: " << b.json;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(b.expect), std::string::npos)
          << b.json << "\n  -> " << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  }
}

// A number beyond the range of a double is an input error naming its field, wherever it is.
TEST(Scene, NumbersBeyondADoubleAreInputErrorsNamingTheField) {
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1e400}]})",
                 {"s.json: geometry[0].radius: the number 1e400 is beyond the range of a double"});
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1}, {"type": "box", "size": [1, 1,
                 1], "transform": {"translate": [0, -2e999, 0]}}]})",
                 {"geometry[1].transform.translate[1]", "-2e999"});
  expect_refused(
      R"({"geometry": [{"type": "curves", "points": [[0, 0, 0, 1], [1, 1, 1, 1e309]]}]})",
      {"geometry[0].points[1][3]"});
  expect_refused("1e400", {"s.json: (the document)"});
}

// Indices are refused beyond 32 bits, never wrapped: 2^32 + 1 is not vertex 1.
TEST(Scene, IndicesBeyond32BitsAreRefusedNotWrapped) {
  const std::string cage = R"("type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0],
      [0, 1, 0]])";
  for (const char* index : {"4294967297", "4294967296", "18446744073709551617", "-1", "1.5"}) {
    const std::string i = index;
    expect_refused(R"({"geometry": [{)" + cage + R"(, "faces": [[0, 1, 2, )" + i + "]]}]}",
                   {"geometry[0].faces[0][3]", "must be an index"});
    expect_refused(R"({"geometry": [{)" + cage + R"(, "faces": [[0, 1, 2, 3]], "creases": [[0, )" +
                       i + ", 1]]}]}",
                   {"geometry[0].creases[0][1]", "must be an index"});
    expect_refused(R"({"geometry": [{)" + cage + R"(, "faces": [[0, 1, 2, 3]], "corners": [[)" + i +
                       ", 1]]}]}",
                   {"geometry[0].corners[0][0]", "must be an index"});
    expect_refused(R"({"geometry": [{"type": "curves", "basis": "linear", "points": [[0, 0, 0, 1],
                       [1, 0, 0, 1]], "segments": [0, )" +
                       i + "]}]}",
                   {"geometry[0].segments[1]", "must be an index"});
  }
  expect_refused(R"({"geometry": [{"type": "curves", "dimension": 4294967297, "points": [[0, 0, 0,
                 1], [1, 0, 0, 1]]}]})",
                 {"geometry[0].dimension"});
}

// Arithmetic on valid numbers that leaves the range (a centre of 1e300 under a scale of 1e300,
// inf - inf = NaN, a point 1e300 away stored as a float, a float weight of 1e300) is refused
// naming the field, never passed on as NaN or infinity.
TEST(Scene, ComputedValuesOutOfRangeAreRefusedNamingTheField) {
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1, "center": [1e300, 0, 0],
                 "transform": {"scale": 1e300}}]})",
                 {"geometry[0].transform: gives a transform that is not finite"});
  expect_refused(R"({"geometry": [{"type": "box", "size": [1, 1, 1], "center": [1e300, 1e300, 0],
                 "transform": [1e300, -1e300, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}]})",
                 {"geometry[0].transform: gives a transform that is not finite"});
  expect_refused(R"({"geometry": [{"type": "grid", "width": 2, "height": 2,
                 "positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1e300]]}]})",
                 {"geometry[0].positions[3]", "out of range"});
  expect_refused(R"({"geometry": [{"type": "grid", "width": 2, "height": 2, "transform": {"scale":
                 1e300}, "positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]]}]})",
                 {"geometry[0].positions[1]", "out of range"});
  expect_refused(R"({"geometry": [{"type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0],
                 [1, 1, 0]], "faces": [[0, 1, 2]], "transform": {"scale": 1e300}}]})",
                 {"geometry[0].transform: it takes vertex 1"});
  expect_refused(R"({"geometry": [{"type": "curves", "points": [[0, 0, 0, 1], [1, 1, 1e39, 1]]}]})",
                 {"geometry[0].points[1]", "float"});
  expect_refused(R"({"geometry": [{"type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0],
                 [1, 1, 0]], "faces": [[0, 1, 2]], "creases": [[0, 1, 1e300]]}]})",
                 {"geometry[0].creases[0]", "float"});
  // A huge normal is a direction like any other.
  const Scene disc = io::parse_scene(
      R"({"geometry": [{"type": "disc", "radius": 1, "normal": [0, 1e300, 1e300]}]})", ".", "s");
  ASSERT_EQ(disc.analytic.size(), 1u);
  EXPECT_NEAR(disc.analytic[0].transform.m[6], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(disc.analytic[0].transform.m[10], std::sqrt(0.5), 1e-12);
}

// A scene voxelizes like its parts: a mesh and an analytic sphere together give the union of
// each alone (they are apart, so nothing else can change).
TEST(Scene, VoxelizesAsTheUnionOfItsParts) {
  ScratchDir dir("scene");
  write_text(dir.file("scene.json"), R"({"geometry": [
    {"type": "sphere", "radius": 1, "center": [-2, 0, 0]},
    {"type": "torus", "major_radius": 1, "minor_radius": 0.3, "center": [2, 0, 0],
     "transform": {"rotate": [30, 0, 0]}}]})");
  const Scene both = io::load_scene(dir.file("scene.json"));
  Scene a, b;
  a.analytic.push_back(both.analytic[0]);
  b.analytic.push_back(both.analytic[1]);
  GridSpec spec;
  spec.resolution = 60;
  const Grid g = make_grid(spec, scene_bounds(both));
  VoxelizeOptions o;
  const VoxelSet vb = voxelize(both, g, o), va = voxelize(a, g, o), vt = voxelize(b, g, o);
  EXPECT_EQ(vb.voxel_count(), va.voxel_count() + vt.voxel_count());
  const VoxelLookup l(vb);
  uint64_t missing = 0;
  va.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { missing += !l.contains(i, j, k); });
  vt.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { missing += !l.contains(i, j, k); });
  EXPECT_EQ(missing, 0u);
}

// Instances of a closed mesh are closed: crosshair keeps every placement 6-separating.
TEST(Scene, InstancesOfAClosedMeshAreSeparating) {
  ScratchDir dir("scene");
  const std::string bunny = test::testdata_path("bunny00.off");
  write_text(dir.file("scene.json"),
             std::string(R"({"geometry": [{"type": "instances", "path": ")") + bunny +
                 R"(", "transforms": [
    {"translate": [0, 0, 0]}, {"translate": [0.25, 0.05, 0], "rotate": [0, 0, 40], "scale": 0.7},
    {"translate": [-0.2, 0.1, 0.15], "rotate": [70, 10, 0], "scale": [0.5, 0.6, 0.4]}]}]})");
  const Scene s = io::load_scene(dir.file("scene.json"));
  ASSERT_EQ(s.instances.size(), 3u);
  GridSpec spec;
  spec.resolution = 120;
  const Grid g = make_grid(spec, scene_bounds(s));
  VoxelizeOptions o;
  const VoxelSet v = voxelize(s, g, o);
  // The same as voxelizing the expanded copies.
  const std::vector<Mesh> copies = scene_meshes(s);
  Scene flat;
  flat.meshes = copies;
  EXPECT_TRUE(voxelize(flat, g, o).sorted_bricks() == v.sorted_bricks());
  for (const Mesh& m : copies) {
    const SeparationReport r = check_separation({m}, v, 6);
    EXPECT_TRUE(r.separating) << m.name << ": " << r.message;
    EXPECT_GT(r.inside_voxels, 100u) << m.name;
  }
}

}  // namespace
}  // namespace topovox
