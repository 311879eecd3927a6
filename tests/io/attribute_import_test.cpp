// Tests of import_mesh's attributes (core/io/src/import.cpp, import_materials.cpp, import_ply.cpp):
// UVs, vertex colours, face materials and materials equal what the file says (models of Debian's
// assimp-testmodels, read back independently here, and PLY files written here), textures found
// beside the model or embedded in it, and missing textures or NaN UVs reported.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/scratch_dir.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/texture_io.h"

namespace topovox {
namespace {

using test::ScratchDir;
using test::write_text;

// Debian's assimp-testmodels (scripts/install-deps.sh installs it; CI has it).
const std::string kModels = "/usr/share/assimp/models";

#define REQUIRE_MODEL(path)                                          \
  if (!std::filesystem::exists(path))                                \
  GTEST_SKIP() << path                                               \
               << " is missing: install Debian's assimp-testmodels " \
                  "(scripts/install-deps.sh)"

// The floats of a glTF accessor (tightly packed or strided float data in an external .bin).
std::vector<float> gltf_floats(const std::string& gltf_path, int accessor) {
  std::ifstream in(gltf_path);
  const nlohmann::json g = nlohmann::json::parse(in);
  const auto& a = g["accessors"][size_t(accessor)];
  const auto& view = g["bufferViews"][a["bufferView"].get<size_t>()];
  const std::string bin = (std::filesystem::path(gltf_path).parent_path() /
                           g["buffers"][view["buffer"].get<size_t>()]["uri"].get<std::string>())
                              .string();
  const std::string bytes = test::read_text(bin);
  const size_t per = a["type"] == "VEC2" ? 2 : a["type"] == "VEC3" ? 3 : 4;
  const size_t stride = view.value("byteStride", size_t(4 * per));
  const size_t start = view.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
  std::vector<float> out(per * a["count"].get<size_t>());
  for (size_t i = 0; i < a["count"].get<size_t>(); ++i)
    std::memcpy(&out[per * i], bytes.data() + start + i * stride, 4 * per);
  return out;
}

TEST(AttributeImport, GltfBoxTexturedKeepsTheFilesUvsAndItsTextureBesideIt) {
  const std::string path = kModels + "/glTF2/BoxTextured-glTF/BoxTextured.gltf";
  REQUIRE_MODEL(path);
  const io::MeshImport in = io::import_mesh(path);
  EXPECT_TRUE(in.warnings.empty()) << in.warnings[0];
  EXPECT_EQ(in.mesh.vertex_count(), 24u);
  EXPECT_EQ(in.mesh.triangle_count(), 12u);
  // glTF's UVs are v-down, as topovox's: exactly the file's TEXCOORD_0 (accessor 3).
  EXPECT_EQ(in.mesh.uvs, gltf_floats(path, 3));
  EXPECT_TRUE(in.mesh.colors.empty());
  // The file's one material (Assimp appends its default material after the file's).
  ASSERT_GE(in.materials.size(), 1u);
  EXPECT_TRUE(in.mesh.face_materials.empty());
  EXPECT_EQ(in.mesh.material, 0u);
  const Material& m = in.materials[0];
  EXPECT_EQ(m.name, "Texture");
  EXPECT_EQ(m.texture_path, (std::filesystem::path(path).parent_path() / "CesiumLogoFlat.png")
                                .lexically_normal()
                                .string());
  EXPECT_TRUE(std::filesystem::exists(m.texture_path));
  ASSERT_TRUE(m.base_color_texture);
  EXPECT_GT(m.base_color_texture->bytes(), 0u);
  EXPECT_EQ(m.uv_transform, (std::array<float, 6>{1, 0, 0, 0, 1, 0}));
}

TEST(AttributeImport, GlbAndEmbeddedGltfDecodeTheSameTextureAsTheFileBesideIt) {
  const std::string dir = kModels + "/glTF2/";
  REQUIRE_MODEL(dir + "BoxTextured-glTF-Binary/BoxTextured.glb");
  const io::MeshImport file = io::import_mesh(dir + "BoxTextured-glTF/BoxTextured.gltf");
  for (const std::string other :
       {"BoxTextured-glTF-Binary/BoxTextured.glb", "BoxTextured-glTF-Embedded/BoxTextured.gltf"}) {
    const io::MeshImport in = io::import_mesh(dir + other);
    EXPECT_TRUE(in.warnings.empty()) << other << ": " << in.warnings[0];
    EXPECT_EQ(in.mesh.uvs, file.mesh.uvs) << other;
    ASSERT_GE(in.materials.size(), 1u) << other;
    EXPECT_EQ(in.mesh.material, 0u) << other;
    ASSERT_TRUE(in.materials[0].base_color_texture) << other;
    const Texture& a = *in.materials[0].base_color_texture;
    const Texture& b = *file.materials[0].base_color_texture;
    EXPECT_EQ(a.bytes(), b.bytes()) << other;
    for (float u : {0.1f, 0.37f, 0.5f, 0.93f})
      for (float v : {0.05f, 0.5f, 0.77f})
        for (float footprint : {0.0f, 0.01f, 0.2f}) {
          const auto x = a.sample(u, v, footprint, footprint);
          const auto y = b.sample(u, v, footprint, footprint);
          for (size_t c = 0; c < 4; ++c) EXPECT_EQ(x[c], y[c]) << other << " at " << u << "," << v;
        }
  }
  const io::MeshImport glb = io::import_mesh(dir + "BoxTextured-glTF-Binary/BoxTextured.glb");
  EXPECT_NE(glb.materials[0].texture_path.find("BoxTextured.glb*0"), std::string::npos)
      << glb.materials[0].texture_path;
}

// The KHR_texture_transform matrix T(offset) R(rotation) S(scale) of glTF's specification, in
// glTF's own (v-down, topovox's) UV space, row-major 2x3.
std::array<double, 6> khr_matrix(const nlohmann::json& t) {
  const double ox = t.contains("offset") ? t["offset"][0].get<double>() : 0.0;
  const double oy = t.contains("offset") ? t["offset"][1].get<double>() : 0.0;
  const double r = t.value("rotation", 0.0);
  const double sx = t.contains("scale") ? t["scale"][0].get<double>() : 1.0;
  const double sy = t.contains("scale") ? t["scale"][1].get<double>() : 1.0;
  const double c = std::cos(r), s = std::sin(r);
  return {c * sx, s * sy, ox, -s * sx, c * sy, oy};
}

TEST(AttributeImport, GltfTextureTransformsEqualTheSpecificationsMatrix) {
  const std::string path = kModels + "/glTF2/textureTransform/TextureTransformTest.gltf";
  REQUIRE_MODEL(path);
  const io::MeshImport in = io::import_mesh(path);
  std::ifstream file(path);
  const nlohmann::json g = nlohmann::json::parse(file);
  size_t checked = 0;
  for (const auto& gm : g["materials"]) {
    const auto& tex = gm["pbrMetallicRoughness"]["baseColorTexture"];
    std::array<double, 6> want{1, 0, 0, 0, 1, 0};
    if (tex.contains("extensions")) want = khr_matrix(tex["extensions"]["KHR_texture_transform"]);
    const std::string name = gm["name"].get<std::string>();
    const Material* m = nullptr;
    for (const Material& x : in.materials)
      if (x.name == name) m = &x;
    ASSERT_TRUE(m) << name;
    for (size_t k = 0; k < 6; ++k)
      EXPECT_NEAR(m->uv_transform[k], want[k], 1e-5) << name << " entry " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 9u);
  // Several materials on one mesh: a material per triangle, each naming one of them.
  EXPECT_FALSE(in.mesh.face_materials.empty());
  EXPECT_EQ(in.mesh.face_materials.size(), in.mesh.triangle_count());
  for (uint32_t k : in.mesh.face_materials) EXPECT_LT(k, in.materials.size());
}

TEST(AttributeImport, ObjMaterialsAndTexturesWithWindowsSeparatorsResolveBesideTheModel) {
  const std::string path = kModels + "/OBJ/spider.obj";
  REQUIRE_MODEL(path);
  const io::MeshImport in = io::import_mesh(path);
  EXPECT_TRUE(in.warnings.empty()) << in.warnings[0];
  size_t textured = 0;
  for (const Material& m : in.materials) {
    if (m.texture_path.empty()) continue;
    EXPECT_TRUE(std::filesystem::exists(m.texture_path)) << m.name << ": " << m.texture_path;
    EXPECT_TRUE(m.base_color_texture) << m.texture_path;
    ++textured;
  }
  EXPECT_GE(textured, 5u);  // the five map_Kd of spider.mtl (".\\wal67ar_small.jpg", ...)
  EXPECT_EQ(in.mesh.face_materials.size(), in.mesh.triangle_count());
  EXPECT_EQ(in.mesh.uvs.size(), 2 * in.mesh.vertex_count());
}

TEST(AttributeImport, ObjVertexColoursAreTheFilesValues) {
  const std::string path = kModels + "/OBJ/cube_with_vertexcolors.obj";
  REQUIRE_MODEL(path);
  const io::MeshImport in = io::import_mesh(path);
  // The file's "v x y z r g b" lines: each imported vertex carries the colour of its position.
  std::ifstream file(path);
  std::vector<std::array<float, 6>> lines;
  for (std::string line; std::getline(file, line);) {
    std::istringstream s(line);
    std::string tag;
    std::array<float, 6> v{};
    if (s >> tag && tag == "v" && s >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5])
      lines.push_back(v);
  }
  ASSERT_EQ(lines.size(), 8u);
  ASSERT_EQ(in.mesh.colors.size(), 4 * in.mesh.vertex_count());
  for (size_t i = 0; i < in.mesh.vertex_count(); ++i) {
    bool found = false;
    for (const auto& v : lines)
      if (v[0] == in.mesh.positions[3 * i] && v[1] == in.mesh.positions[3 * i + 1] &&
          v[2] == in.mesh.positions[3 * i + 2]) {
        found = true;
        for (size_t c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(in.mesh.colors[4 * i + c], v[3 + c]);
        EXPECT_EQ(in.mesh.colors[4 * i + 3], 1.0f);
      }
    EXPECT_TRUE(found) << "vertex " << i;
  }
}

TEST(AttributeImport, ColladaDuckHasItsTextureAndUvsPerVertex) {
  const std::string path = kModels + "/Collada/duck.dae";
  REQUIRE_MODEL(path);
  const io::MeshImport in = io::import_mesh(path);
  EXPECT_TRUE(in.warnings.empty()) << in.warnings[0];
  EXPECT_EQ(in.mesh.uvs.size(), 2 * in.mesh.vertex_count());
  bool textured = false;
  for (const Material& m : in.materials)
    if (m.base_color_texture) {
      textured = true;
      EXPECT_EQ(std::filesystem::path(m.texture_path).filename(), "duckCM.tga");
    }
  EXPECT_TRUE(textured);
}

TEST(AttributeImport, AMissingTextureIsAWarningAndTheMaterialKeepsItsColour) {
  ScratchDir dir("attr_import");
  write_text(dir.file("m.mtl"),
             "newmtl red\nKd 0.5 0.25 0.125\nd 0.75\nmap_Kd textures/gone.png\n");
  write_text(dir.file("t.obj"),
             "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl red\n"
             "f 1/1 2/2 3/3\n");
  const io::MeshImport in = io::import_mesh(dir.file("t.obj"));
  ASSERT_EQ(in.warnings.size(), 1u);
  EXPECT_NE(in.warnings[0].find("gone.png"), std::string::npos) << in.warnings[0];
  const Material* red = nullptr;
  for (const Material& m : in.materials)
    if (m.name == "red") red = &m;
  ASSERT_TRUE(red);
  EXPECT_FALSE(red->base_color_texture);
  EXPECT_EQ(red->base_color, (std::array<float, 4>{0.5f, 0.25f, 0.125f, 0.75f}));  // d: alpha
  // OBJ's vt are v-up: flipped.
  EXPECT_EQ(in.mesh.uvs, (std::vector<float>{0, 1, 1, 1, 0, 0}));
  // Without texture decoding the path is kept and nothing is warned.
  io::ImportOptions paths_only;
  paths_only.textures = false;
  const io::MeshImport quiet = io::import_mesh(dir.file("t.obj"), paths_only);
  EXPECT_TRUE(quiet.warnings.empty());
}

std::string ply_header(const std::string& vertex_props, const std::string& face_props, int vertices,
                       int faces) {
  return "ply\nformat ascii 1.0\nelement vertex " + std::to_string(vertices) + "\n" +
         "property float x\nproperty float y\nproperty float z\n" + vertex_props + "element face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\n" + face_props +
         "end_header\n";
}

TEST(AttributeImport, PlyColoursUvsAndFaceMaterialsAreReadInTheirConventions) {
  ScratchDir dir("attr_import");
  const std::string text = ply_header(
                               "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                               "property uchar alpha\nproperty float s\nproperty float t\n",
                               "property uchar material_index\n", 4, 2) +
                           "0 0 0 255 128 0 64 0 0\n1 0 0 0 0 255 255 1 0\n1 1 0 10 20 30 40 1 1\n"
                           "0 1 0 1 2 3 4 0.25 0.75\n4 0 1 2 3 2\n3 0 2 3 0\n";
  const io::MeshImport in = io::import_mesh(write_text(dir.file("c.ply"), text));
  const uint8_t bytes[4][4] = {{255, 128, 0, 64}, {0, 0, 255, 255}, {10, 20, 30, 40}, {1, 2, 3, 4}};
  ASSERT_EQ(in.mesh.colors.size(), 16u);
  for (size_t v = 0; v < 4; ++v) {
    for (size_t c = 0; c < 3; ++c)  // integer colours are sRGB-encoded
      EXPECT_FLOAT_EQ(in.mesh.colors[4 * v + c], srgb_to_linear(bytes[v][c] / 255.0f));
    EXPECT_FLOAT_EQ(in.mesh.colors[4 * v + 3], bytes[v][3] / 255.0f);  // alpha linear
  }
  // PLY's texture coordinates are v-up: flipped.
  EXPECT_EQ(in.mesh.uvs, (std::vector<float>{0, 1, 1, 1, 1, 0, 0.25f, 0.25f}));
  // The quad's two triangles take its material 2, the triangle 0; three materials for 0..2.
  EXPECT_EQ(in.mesh.face_materials, (std::vector<uint32_t>{2, 2, 0}));
  EXPECT_EQ(in.materials.size(), 3u);
  // load_mesh still reads the geometry alone.
  const Mesh plain = io::load_mesh(dir.file("c.ply"));
  EXPECT_TRUE(plain.uvs.empty() && plain.colors.empty() && plain.face_materials.empty());
  EXPECT_EQ(plain.triangles, in.mesh.triangles);
}

TEST(AttributeImport, BinaryPlyAttributesEqualTheAsciiOnesInEitherByteOrder) {
  ScratchDir dir("attr_import");
  const std::string props =
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float u\n"
      "property float v\n";
  const std::string ascii = ply_header(props, "property ushort material_index\n", 3, 1) +
                            "0 0 0 200 100 50 0.25 0.5\n1 0 0 0 0 0 1 0\n0 1 0 255 255 255 0 1\n"
                            "3 0 1 2 7\n";
  const io::MeshImport want = io::import_mesh(write_text(dir.file("a.ply"), ascii));
  for (const bool big : {false, true}) {
    std::string body;
    const auto put = [&](const void* p, size_t n) {
      std::string b(static_cast<const char*>(p), n);
      if (big) std::reverse(b.begin(), b.end());
      body += b;
    };
    const float xyz[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const uint8_t rgb[3][3] = {{200, 100, 50}, {0, 0, 0}, {255, 255, 255}};
    const float uv[3][2] = {{0.25f, 0.5f}, {1, 0}, {0, 1}};
    for (int k = 0; k < 3; ++k) {
      for (float c : xyz[k]) put(&c, 4);
      body.append(reinterpret_cast<const char*>(rgb[k]), 3);
      for (float c : uv[k]) put(&c, 4);
    }
    body += '\3';
    for (int32_t i : {0, 1, 2}) put(&i, 4);
    const uint16_t material = 7;
    put(&material, 2);
    std::string header = ply_header(props, "property ushort material_index\n", 3, 1);
    header.replace(header.find("ascii"), 5, big ? "binary_big_endian" : "binary_little_endian");
    const io::MeshImport in = io::import_mesh(write_text(dir.file("b.ply"), header + body));
    EXPECT_EQ(in.mesh.colors, want.mesh.colors) << big;
    EXPECT_EQ(in.mesh.uvs, want.mesh.uvs) << big;
    EXPECT_TRUE(in.mesh.face_materials.empty()) << big;  // one material for the whole mesh
    EXPECT_EQ(in.mesh.material, 7u) << big;
    EXPECT_EQ(in.materials.size(), 8u) << big;
  }
  EXPECT_EQ(want.mesh.material, 7u);
}

TEST(AttributeImport, PlyFloatColoursAreLinear) {
  ScratchDir dir("attr_import");
  const std::string text =
      ply_header("property float red\nproperty float green\nproperty float blue\n", "", 3, 1) +
      "0 0 0 0.5 0.25 1\n1 0 0 0 0 0\n0 1 0 1 1 1\n3 0 1 2\n";
  const io::MeshImport in = io::import_mesh(write_text(dir.file("f.ply"), text));
  EXPECT_EQ(in.mesh.colors, (std::vector<float>{0.5f, 0.25f, 1, 1, 0, 0, 0, 1, 1, 1, 1, 1}));
  EXPECT_TRUE(in.materials.empty());
}

// import_mesh(path) must fail with kInvalidArgument, its message naming the file and `why`.
void expect_import_refused(const std::string& path, const std::string& why) {
  try {
    io::import_mesh(path);
    ADD_FAILURE() << path << " accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(AttributeImport, NanUvsAndOutOfRangeMaterialsAreRefusedNamingTheFile) {
  ScratchDir dir("attr_import");
  const std::string nan_uv =
      write_text(dir.file("nan.ply"), ply_header("property float u\nproperty float v\n", "", 3, 1) +
                                          "0 0 0 0 0\n1 0 0 nan 0\n0 1 0 1 1\n3 0 1 2\n");
  expect_import_refused(nan_uv, "vertex 1 has a texture coordinate that is not finite");
  // The geometry alone is fine: load_mesh (no attributes) is unchanged.
  EXPECT_EQ(io::load_mesh(nan_uv).triangle_count(), 1u);
  const std::string nan_colour = write_text(
      dir.file("nanc.ply"),
      ply_header("property float red\nproperty float green\nproperty float blue\n", "", 3, 1) +
          "0 0 0 0 0 0\n1 0 0 0 0 0\n0 1 0 1 -inf 1\n3 0 1 2\n");
  expect_import_refused(nan_colour, "vertex 2 has a colour that is not finite");
  const std::string big =
      write_text(dir.file("big.ply"), ply_header("", "property int material_index\n", 3, 1) +
                                          "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 70000\n");
  expect_import_refused(big, "material_index 70000 is not in [0, 65535]");
}

}  // namespace
}  // namespace topovox
