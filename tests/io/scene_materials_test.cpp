// Tests of the scene file's materials (core/io/src/scene_materials.cpp): the "materials" table,
// integer labels and names per geometry, "color" (sRGB in, linear stored), mesh files' own
// materials appended with an offset, instance overrides, and every error naming its field.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "scene_refusal.h"
#include "support/scratch_dir.h"
#include "topovox/io/scene_io.h"

namespace topovox {
namespace {

using test::expect_refused;
using test::ScratchDir;
using test::write_text;

Scene parse(const std::string& text, const std::string& dir = ".", bool attributes = false,
            io::SceneReport* report = nullptr) {
  io::SceneOptions options;
  options.attributes = attributes;
  return io::parse_scene(text, dir, "s.json", options, report);
}

TEST(SceneMaterials, TheTableGivesLabelsByIndexOrNameAndColoursAreSrgb) {
  const Scene s = parse(R"({"materials": [
      {"name": "steel"}, {"name": "wood", "color": [1, 0.5, 0], "uv_transform": [2, 0, 0.5, 0, 2, 0]},
      {"name": "glass", "color": [0, 0, 1, 0.25]}],
    "geometry": [
      {"type": "sphere", "radius": 1},
      {"type": "sphere", "radius": 1, "material": "wood"},
      {"type": "box", "size": [1, 1, 1], "material": 2},
      {"type": "torus", "major_radius": 2, "minor_radius": 0.5, "material": "glass",
       "color": [0.5, 0.5, 0.5]}]})");
  ASSERT_EQ(s.analytic.size(), 4u);
  EXPECT_EQ(s.analytic[0].material, 0u);  // no material: entry 0
  EXPECT_EQ(s.analytic[1].material, 1u);
  EXPECT_EQ(s.analytic[2].material, 2u);
  // A colour makes a material of its own: glass with this base colour.
  ASSERT_EQ(s.materials.size(), 4u);
  EXPECT_EQ(s.analytic[3].material, 3u);
  EXPECT_EQ(s.materials[1].name, "wood");
  EXPECT_EQ(s.materials[1].base_color, (std::array<float, 4>{1, srgb_to_linear(0.5f), 0, 1}));
  EXPECT_EQ(s.materials[1].uv_transform, (std::array<float, 6>{2, 0, 0.5f, 0, 2, 0}));
  EXPECT_EQ(s.materials[2].base_color[3], 0.25f);  // alpha linear
  const float grey = srgb_to_linear(0.5f);
  EXPECT_EQ(s.materials[3].base_color, (std::array<float, 4>{grey, grey, grey, 1}));
}

TEST(SceneMaterials, IntegerLabelsWithoutATableAreMaterialsOfTheirOwn) {
  const Scene s = parse(R"({"geometry": [
      {"type": "sphere", "radius": 1, "material": 3},
      {"type": "sphere", "radius": 1},
      {"type": "box", "size": [1, 1, 1], "color": [0, 1, 0]}]})");
  // Labels 0..3, then the colour material.
  ASSERT_EQ(s.materials.size(), 5u);
  EXPECT_EQ(s.analytic[0].material, 3u);
  EXPECT_EQ(s.analytic[1].material, 0u);
  EXPECT_EQ(s.analytic[2].material, 4u);
  EXPECT_EQ(s.materials[4].base_color, (std::array<float, 4>{0, 1, 0, 1}));
  // No material anywhere: no materials (the default one, implied).
  EXPECT_TRUE(parse(R"({"geometry": [{"type": "sphere", "radius": 1}]})").materials.empty());
}

TEST(SceneMaterials, EveryGeometryTypeTakesAMaterialAndInstancesOverride) {
  ScratchDir dir("scene_materials");
  write_text(dir.file("tri.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const Scene s = parse(R"({"materials": [{"name": "a"}, {"name": "b"}],
    "geometry": [
      {"type": "mesh", "path": "tri.off", "material": "b"},
      {"type": "instances", "path": "tri.off", "transforms": [{"scale": 2}, {"scale": 3}],
       "material": 1},
      {"type": "points", "points": [[0, 0, 0, 0.1], [1, 0, 0, 0.1]], "material": "b"},
      {"type": "curves", "basis": "linear", "points": [[0, 0, 0, 0.1], [1, 0, 0, 0.1]],
       "material": 1},
      {"type": "grid", "width": 2, "height": 2, "positions": [[0, 0, 1], [1, 0, 1], [0, 1, 1],
       [1, 1, 1]], "material": 1},
      {"type": "subdivision", "path": "tri.off", "material": "b"}]})",
                        dir.path().string());
  EXPECT_EQ(s.meshes[0].material, 1u);
  EXPECT_EQ(s.meshes[1].material, 1u);  // the grid
  for (const Instance& i : s.instances) EXPECT_EQ(i.material, std::optional<uint32_t>(1));
  for (const Analytic& a : s.analytic) EXPECT_EQ(a.material, 1u);
  EXPECT_EQ(s.curves[0].material, 1u);
  EXPECT_EQ(s.subdivision[0].material, 1u);
}

TEST(SceneMaterials, MeshFilesMaterialsAreAppendedWithAnOffsetAndTheirTexturesWarned) {
  ScratchDir dir("scene_materials");
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
      "property uchar material_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 1\n"
      "3 0 2 3 0\n";
  write_text(dir.file("two.ply"), ply);
  io::SceneReport report;
  const std::string text = R"({"materials": [{"name": "x"},
      {"name": "tex", "texture": "missing.png"}],
    "geometry": [{"type": "mesh", "path": "two.ply"}, {"type": "mesh", "path": "two.ply"},
                 {"type": "mesh", "path": "two.ply", "material": "x"}]})";
  const Scene s = parse(text, dir.path().string(), true, &report);
  // The table (2), then each file's two materials.
  ASSERT_EQ(s.materials.size(), 6u);
  EXPECT_EQ(s.meshes[0].face_materials, (std::vector<uint32_t>{3, 2}));
  EXPECT_EQ(s.meshes[1].face_materials, (std::vector<uint32_t>{5, 4}));
  EXPECT_TRUE(s.meshes[2].face_materials.empty());  // the scene's material replaces the file's
  EXPECT_EQ(s.meshes[2].material, 0u);
  // The table's missing texture: a warning naming the field, the path kept, no texture.
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("materials[1].texture"), std::string::npos)
      << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("missing.png"), std::string::npos) << report.warnings[0];
  EXPECT_FALSE(s.materials[1].base_color_texture);
  EXPECT_EQ(s.materials[1].texture_path, dir.file("missing.png"));
  EXPECT_EQ(report.triangles, 6u);
  // Without attributes the files' materials are not read (geometry only, as before).
  const Scene plain = parse(text, dir.path().string());
  EXPECT_EQ(plain.materials.size(), 2u);
  EXPECT_TRUE(plain.meshes[0].face_materials.empty());
}

TEST(SceneMaterials, EachTextureIsDecodedOncePerSceneWhateverUsesIt) {
  const std::string dir = "/usr/share/assimp/models/glTF2/BoxTextured-glTF";
  if (!std::filesystem::exists(dir + "/BoxTextured.gltf"))
    GTEST_SKIP() << dir << " is missing: install Debian's assimp-testmodels";
  io::SceneReport report;
  // The model twice and its texture once more from the table (a path relative to the scene).
  const Scene s = parse(R"({"materials": [{"name": "logo", "texture": "CesiumLogoFlat.png"}],
    "geometry": [{"type": "mesh", "path": "BoxTextured.gltf"},
                 {"type": "instances", "path": "BoxTextured.gltf", "transforms": [{"scale": 2}]},
                 {"type": "sphere", "radius": 1, "material": "logo"}]})",
                        dir, true, &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  const Texture* texture = s.materials[0].base_color_texture.get();
  ASSERT_TRUE(texture);
  size_t users = 0;
  for (const Material& m : s.materials)
    if (m.base_color_texture) {
      EXPECT_EQ(m.base_color_texture.get(), texture) << m.name;
      ++users;
    }
  EXPECT_EQ(users, 3u);
  // The files' materials follow the table: the mesh's and the prototype's point at their own.
  EXPECT_EQ(s.materials[s.meshes[0].material].name, "Texture");
  EXPECT_EQ(s.materials[s.prototypes[0].material].name, "Texture");
  EXPECT_NE(s.meshes[0].material, s.prototypes[0].material);
  EXPECT_EQ(s.meshes[0].uvs.size(), 48u);
}

TEST(SceneMaterials, BadMaterialsAreErrorsNamingTheField) {
  expect_refused(R"({"materials": [{"name": "a"}], "geometry": [{"type": "sphere", "radius": 1,
                 "material": "b"}]})",
                 {"s.json: geometry[0].material: 'b' is not one of the scene's materials (a)"});
  expect_refused(R"({"materials": [{"name": "a"}], "geometry": [{"type": "sphere", "radius": 1,
                 "material": 1}]})",
                 {"geometry[0].material: 1 is not below the 1 entries"});
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1, "material": "b"}]})",
                 {"geometry[0].material", "no \"materials\" table"});
  for (const char* bad : {"-1", "65536", "4294967297", "1.5", "1e300", "true"})
    expect_refused(
        R"({"geometry": [{"type": "sphere", "radius": 1, "material": )" + std::string(bad) + "}]}",
        {"geometry[0].material: must be a material label in [0, 65535]"});
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1, "color": [1, 2, 0]}]})",
                 {"geometry[0].color[1]: must be in [0, 1]"});
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1, "color": [1, 0]}]})",
                 {"geometry[0].color: must be [r, g, b] or [r, g, b, a]"});
  expect_refused(R"({"geometry": [{"type": "sphere", "radius": 1, "color": [1, 0, "x"]}]})",
                 {"geometry[0].color[2]: must be a number"});
  expect_refused(R"({"materials": [{"name": "a"}, {"name": "a"}], "geometry": [{"type":
                 "sphere", "radius": 1}]})",
                 {"materials[1].name: 'a' names an earlier material too"});
  expect_refused(R"({"materials": [{"colour": [1, 1, 1]}], "geometry": [{"type": "sphere",
                 "radius": 1}]})",
                 {"materials[0].colour: unknown field"});
  expect_refused(R"({"materials": [{"uv_transform": [1, 0, 0, 0, 1]}], "geometry": [{"type":
                 "sphere", "radius": 1}]})",
                 {"materials[0].uv_transform: must be 6 numbers"});
  expect_refused(R"({"materials": [{"uv_transform": [1, 0, 1e39, 0, 1, 0]}], "geometry":
                 [{"type": "sphere", "radius": 1}]})",
                 {"materials[0].uv_transform[2]", "range of a float"});
  expect_refused(R"({"materials": [], "geometry": [{"type": "sphere", "radius": 1}]})",
                 {"materials: must be a non-empty array"});
}

}  // namespace
}  // namespace topovox
