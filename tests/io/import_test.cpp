// Tests of load_mesh (core/io/src/import.cpp): formats, transforms, skipped primitives, and the
// rejection of missing files, NaN coordinates and bad indices.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"

namespace topovox {
namespace {

using test::ScratchDir;
using test::write_text;

// The unit cube [0,1]^3 scaled to [lo, hi]: its 8 corners and 6 quads (outward facing).
const char* const kCubeVertices[8] = {"0 0 0", "1 0 0", "1 1 0", "0 1 0",
                                      "0 0 1", "1 0 1", "1 1 1", "0 1 1"};
const int kCubeQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                              {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::string cube_off() {
  std::string s = "OFF\n8 6 0\n";
  for (const char* v : kCubeVertices) s += std::string(v) + "\n";
  for (const auto& q : kCubeQuads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
         " " + std::to_string(q[3]) + "\n";
  return s;
}

std::string cube_obj() {
  std::string s = "# cube\n";
  for (const char* v : kCubeVertices) s += "v " + std::string(v) + "\n";
  for (const auto& q : kCubeQuads)
    s += "f " + std::to_string(q[0] + 1) + " " + std::to_string(q[1] + 1) + " " +
         std::to_string(q[2] + 1) + " " + std::to_string(q[3] + 1) + "\n";
  return s;
}

std::string cube_ply() {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const char* v : kCubeVertices) s += std::string(v) + "\n";
  for (const auto& q : kCubeQuads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
         " " + std::to_string(q[3]) + "\n";
  return s;
}

std::string cube_stl() {
  const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  std::string s = "solid cube\n";
  for (size_t t = 0; t < box.triangle_count(); ++t) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const Vec3d v = box.vertex(box.triangles[3 * t + size_t(c)]);
      s += "   vertex " + std::to_string(v.x) + " " + std::to_string(v.y) + " " +
           std::to_string(v.z) + "\n";
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid cube\n";
}

void expect_unit_cube(const Mesh& mesh, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(validate(mesh).ok()) << validate(mesh).message();
  EXPECT_EQ(mesh.triangle_count(), 12u);
  EXPECT_EQ(mesh.quad_count(), 0u);
  const Box3d b = referenced_bounds(mesh);
  EXPECT_EQ(b.lo.x, 0);
  EXPECT_EQ(b.lo.y, 0);
  EXPECT_EQ(b.lo.z, 0);
  EXPECT_EQ(b.hi.x, 1);
  EXPECT_EQ(b.hi.y, 1);
  EXPECT_EQ(b.hi.z, 1);
}

TEST(Import, LoadsOffPlyStlObj) {
  ScratchDir dir("io_import");
  for (const auto& [name, text] : {std::pair{"cube.off", cube_off()},
                                   {"cube.obj", cube_obj()},
                                   {"cube.ply", cube_ply()},
                                   {"cube.stl", cube_stl()}}) {
    io::ImportStats stats;
    const Mesh mesh = io::load_mesh(write_text(dir.file(name), text), &stats);
    expect_unit_cube(mesh, name);
    EXPECT_EQ(stats.triangles, 12u) << name;
    EXPECT_EQ(stats.skipped_primitives, 0u) << name;
    EXPECT_EQ(mesh.name, name);
  }
}

TEST(Import, LoadsRealMeshWithEveryTriangle) {
  io::ImportStats stats;
  const Mesh bunny = io::load_mesh(test::testdata_path("bunny00.off"), &stats);
  // The OFF header of bunny00.off: 37706 vertices, 75408 triangles.
  EXPECT_EQ(bunny.triangle_count(), 75408u);
  EXPECT_EQ(stats.triangles, 75408u);
  EXPECT_TRUE(validate(bunny).ok());
}

TEST(Import, AppliesNodeTransforms) {
  ScratchDir dir("io_import");
  // One triangle in a glTF node translated by (10, 20, 30) and scaled by 2.
  const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::ofstream(dir.file("tri.bin"), std::ios::binary)
      .write(reinterpret_cast<const char*>(tri), sizeof tri);
  write_text(dir.file("tri.gltf"), R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "translation": [10, 20, 30], "scale": [2, 2, 2]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "buffers": [{"byteLength": 36, "uri": "tri.bin"}]})");
  const Mesh mesh = io::load_mesh(dir.file("tri.gltf"));
  ASSERT_EQ(mesh.triangle_count(), 1u);
  const Box3d b = referenced_bounds(mesh);
  EXPECT_EQ(b.lo.x, 10);
  EXPECT_EQ(b.lo.y, 20);
  EXPECT_EQ(b.lo.z, 30);
  EXPECT_EQ(b.hi.x, 12);
  EXPECT_EQ(b.hi.y, 22);
  EXPECT_EQ(b.hi.z, 30);
}

TEST(Import, MergesMeshesAndSkipsPointsAndLines) {
  ScratchDir dir("io_import");
  // Two objects (two Assimp meshes), a point and a line.
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nv 6 5 5\nv 5 6 5\n"
      "o first\nf 1 2 3\np 1\nl 1 2\n"
      "o second\nf 4 5 6\n";
  io::ImportStats stats;
  const Mesh mesh = io::load_mesh(write_text(dir.file("mixed.obj"), obj), &stats);
  EXPECT_EQ(mesh.triangle_count(), 2u);
  EXPECT_EQ(stats.triangles, 2u);
  EXPECT_EQ(stats.skipped_primitives, 2u);
  ASSERT_TRUE(validate(mesh).ok());
  const Box3d b = referenced_bounds(mesh);
  EXPECT_EQ(b.lo.x, 0);
  EXPECT_EQ(b.hi.x, 6);
  EXPECT_EQ(b.hi.y, 6);
  EXPECT_EQ(b.hi.z, 5);
}

TEST(Import, RejectsNaNAndBadIndices) {
  ScratchDir dir("io_import");
  const std::pair<std::string, std::string> bad[] = {
      {"nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"},
      {"nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n"},
      {"index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"},
      {"index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"},
      {"index.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"},
      {"short.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"points.obj", "v 0 0 0\nv 1 0 0\np 1\nl 1 2\n"},
      {"garbage.ply", "ply\nthis is not a ply file\n"},
  };
  for (const auto& [name, text] : bad) {
    const std::string path = write_text(dir.file(name), text);
    try {
      io::load_mesh(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << name << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      if (name.starts_with("nan")) {
        EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(Import, MissingFileIsNotFound) {
  ScratchDir dir("io_import");
  const std::string path = dir.file("no_such_mesh.obj");
  try {
    io::load_mesh(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace topovox
