// The scene gate's attribute fields without a server: materials, uvs, vertex colours, face and
// geometry materials and instance overrides round-trip bit for bit (the instances' order kept);
// bad ones are refused naming the field before anything is copied; inline textures are sized
// before they are decoded and counted against the job's budget.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <limits>
#include <tuple>

#include "support/test_meshes.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

// A scene with every attribute field set to something other than its default.
Scene attributed_scene() {
  Scene scene;
  for (const char* name : {"red", "", "glass"}) {
    Material m;
    m.name = name;
    scene.materials.push_back(m);
  }
  scene.materials[0].base_color = {1, 0, 0, 1};
  scene.materials[2].base_color = {0.25f, 0.5f, 0.75f, 0.125f};
  scene.materials[2].uv_transform = {2, 0, 0.5f, 0, -1, 1};
  Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  for (size_t v = 0; v < box.vertex_count(); ++v) {
    box.uvs.insert(box.uvs.end(), {0.1f * float(v), 1 - 0.05f * float(v)});
    box.colors.insert(box.colors.end(), {1, 0.5f, float(v) / 8, 1});
  }
  for (size_t f = 0; f < box.triangle_count(); ++f) box.face_materials.push_back(uint32_t(f % 3));
  box.material = 2;
  scene.meshes.push_back(box);
  Mesh plain = test::make_box({2, 0, 0}, {3, 1, 1});
  plain.material = 1;
  scene.prototypes = {test::make_octahedron(0.5, {0, 0, 0}), plain};
  // Interleaved prototypes and overrides: the server must keep this order (geometry indices).
  scene.instances = {{0, Affine::translation({5, 0, 0}), std::nullopt},
                     {1, Affine::translation({0, 5, 0}), 2},
                     {0, Affine::translation({0, 0, 5}), std::nullopt},
                     {0, Affine::translation({5, 5, 0}), 1}};
  Analytic a;
  a.material = 1;
  a.transform = Affine::translation({-3, 0, 0});
  scene.analytic.push_back(a);
  Curves c;
  c.basis = Curves::Basis::kLinear;
  c.points = {0, 0, -2, 0.1f, 1, 0, -2, 0.1f, 2, 1, -2, 0.1f};
  c.segments = {0, 1};
  c.colors = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0.5f};
  c.material = 2;
  scene.curves.push_back(c);
  SubdivisionMesh s;
  s.positions = {0, 0, 8, 1, 0, 8, 1, 1, 8, 0, 1, 8};
  s.face_sizes = {4};
  s.indices = {0, 1, 2, 3};
  s.material = 1;
  scene.subdivision.push_back(s);
  return scene;
}

Status gate(const v1::Scene& scene, wire::SceneData* data, const wire::SceneLimits& limits = {}) {
  v1::Scene parsed;  // through the bytes, as a server gets it
  EXPECT_TRUE(parsed.ParseFromString(scene.SerializeAsString()));
  return wire::scene_from_proto(parsed, limits, data);
}

TEST(AttributeSceneGate, EveryAttributeFieldRoundTripsBitForBitAndInstancesKeepTheirOrder) {
  const Scene scene = attributed_scene();
  ASSERT_TRUE(validate(scene).ok());
  wire::SceneData data;
  const Status s = gate(wire::to_proto(scene), &data);
  ASSERT_TRUE(s.ok()) << s.message();
  const Scene& got = data.scene;
  ASSERT_EQ(got.materials.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(got.materials[i].name, scene.materials[i].name);
    EXPECT_EQ(got.materials[i].base_color, scene.materials[i].base_color);
    EXPECT_EQ(got.materials[i].uv_transform, scene.materials[i].uv_transform);
    EXPECT_FALSE(got.materials[i].base_color_texture);
  }
  const Mesh &m = got.meshes.at(0), &want = scene.meshes[0];
  EXPECT_EQ(m.uvs, want.uvs);
  EXPECT_EQ(m.colors, want.colors);
  EXPECT_EQ(m.face_materials, want.face_materials);
  EXPECT_EQ(m.material, 2u);
  ASSERT_EQ(got.instances.size(), scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance &a = got.instances[i], &b = scene.instances[i];
    EXPECT_EQ(a.transform.m, b.transform.m) << "instance " << i << " moved";
    EXPECT_EQ(a.material, b.material) << i;
    // Prototype indices may be renumbered; the geometry must not be.
    EXPECT_EQ(got.prototypes[a.prototype].positions, scene.prototypes[b.prototype].positions);
    EXPECT_EQ(got.prototypes[a.prototype].material, scene.prototypes[b.prototype].material);
  }
  EXPECT_EQ(got.analytic.at(0).material, 1u);
  EXPECT_EQ(got.curves.at(0).material, 2u);
  EXPECT_EQ(got.curves.at(0).colors, scene.curves[0].colors);
  EXPECT_EQ(got.subdivision.at(0).material, 1u);
  // The converted scene's size counts the attribute arrays.
  wire::SceneData bare;
  Scene without = scene;
  without.meshes[0].uvs.clear();
  without.meshes[0].colors.clear();
  ASSERT_TRUE(gate(wire::to_proto(without), &bare).ok());
  EXPECT_GE(data.bytes, bare.bytes + 4 * (want.uvs.size() + want.colors.size()));
}

// Each case breaks one field of a good scene; the gate must name it (and refuse, not clamp).
TEST(AttributeSceneGate, BadAttributesAreInvalidArgumentNamingTheField) {
  const v1::Scene good = wire::to_proto(attributed_scene());
  struct Case {
    const char* expect;
    std::function<void(v1::Scene&)> breaks;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Case> cases = {
      {"scene.meshes[0].uvs: has 15 values; give 0 or 16 (2 per vertex)",
       [](v1::Scene& s) { s.mutable_meshes(0)->mutable_uvs()->RemoveLast(); }},
      {"scene.meshes[0].colors: has 33 values; give 0 or 32 (4 per vertex)",
       [](v1::Scene& s) { s.mutable_meshes(0)->add_colors(1); }},
      {"scene.meshes[0].uvs[3] is not finite",
       [&](v1::Scene& s) { s.mutable_meshes(0)->set_uvs(3, nan); }},
      {"scene.meshes[0].colors[5] is not finite",
       [](v1::Scene& s) {
         s.mutable_meshes(0)->set_colors(5, std::numeric_limits<float>::infinity());
       }},
      {"scene.meshes[0].face_materials: has 11 values; give 0 or 12",
       [](v1::Scene& s) { s.mutable_meshes(0)->mutable_face_materials()->RemoveLast(); }},
      {"scene.meshes[0].face_materials[4] = 3 is out of range (3 materials)",
       [](v1::Scene& s) { s.mutable_meshes(0)->set_face_materials(4, 3); }},
      {"scene.meshes[0].material = 4000000000 is out of range (3 materials)",
       [](v1::Scene& s) { s.mutable_meshes(0)->set_material(4000000000u); }},
      {"scene.instances[1].material = 3 is out of range",
       [](v1::Scene& s) { s.mutable_instances(1)->set_material(3); }},
      {"scene.analytic[0].material = 1 is out of range (the scene has no materials",
       [](v1::Scene& s) {
         s.clear_materials();
         s.mutable_meshes(0)->clear_face_materials();
         s.mutable_meshes(0)->set_material(0);
         for (auto& m : *s.mutable_meshes()) m.set_material(0);
         for (auto& i : *s.mutable_instances()) i.clear_material();
       }},
      {"scene.curves[0].colors: has 8 values; give 0 or 12 (4 per control point)",
       [](v1::Scene& s) { s.mutable_curves(0)->mutable_colors()->Truncate(8); }},
      {"scene.subdivision_surfaces[0].material = 9 is out of range",
       [](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_material(9); }},
      {"scene.materials[2].base_color[1] = 1.500000 is not in [0, 1]",
       [](v1::Scene& s) { s.mutable_materials(2)->set_base_color(1, 1.5f); }},
      {"scene.materials[0].base_color: has 3 values; give 0 (white) or 4",
       [](v1::Scene& s) { s.mutable_materials(0)->mutable_base_color()->RemoveLast(); }},
      {"scene.materials[2].uv_transform: has 5 values",
       [](v1::Scene& s) { s.mutable_materials(2)->mutable_uv_transform()->RemoveLast(); }},
      {"scene.materials[2].uv_transform[0] is not finite",
       [&](v1::Scene& s) { s.mutable_materials(2)->set_uv_transform(0, nan); }},
      {"scene.materials[1].base_color_texture.format: 'gif' is not a known image format",
       [](v1::Scene& s) {
         s.mutable_materials(1)->mutable_base_color_texture()->set_format("gif");
         s.mutable_materials(1)->mutable_base_color_texture()->set_data("GIF89a");
       }},
      {"scene.materials[1].base_color_texture.data: is empty",
       [](v1::Scene& s) {
         s.mutable_materials(1)->mutable_base_color_texture()->set_format("png");
       }},
  };
  for (const Case& c : cases) {
    v1::Scene bad = good;
    c.breaks(bad);
    wire::SceneData data;
    const Status s = gate(bad, &data);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.expect << ": " << s.message();
    EXPECT_NE(s.message().find(c.expect), std::string::npos) << s.message();
  }
  // Too many materials: refused by the count, before one is converted.
  v1::Scene many = good;
  for (size_t i = 0; i < wire::kMaxMaterials; ++i) many.add_materials();
  wire::SceneData data;
  const Status s = gate(many, &data);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("scene.materials: 65539 materials exceed the limit of 65536"),
            std::string::npos)
      << s.message();
}

TEST(AttributeSceneGate, AttributeArraysCountAgainstTheMemoryBudgetBeforeTheyAreCopied) {
  Scene scene;
  Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  scene.meshes.push_back(box);
  v1::Scene message = wire::to_proto(scene);
  wire::SceneData data;
  ASSERT_TRUE(gate(message, &data).ok());
  // A budget the plain scene fits but not with 8 million extra floats of colours (wrong size
  // anyway: the budget must refuse first, from the lengths, as nothing is copied yet).
  wire::SceneLimits limits;
  limits.memory_budget = data.bytes + (1u << 20);
  ASSERT_TRUE(gate(message, &data, limits).ok());
  message.mutable_meshes(0)->mutable_colors()->Resize(8 << 20, 0.5f);
  const Status s = gate(message, &data, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.message();
  EXPECT_NE(s.message().find("--memory-budget-mib"), std::string::npos) << s.message();
}

// A decoder of a made-up image format (8 bytes: width, height as little-endian uint32; texels
// never stored) holding 16 bytes a texel, as io's textures do, that counts the images it
// "allocates": the gate must give it the budget's remainder and it refuses from the header.
class FakeDecoder final : public wire::TextureDecoder {
 public:
  class Flat final : public Texture {
   public:
    explicit Flat(uint64_t bytes) : bytes_(bytes) {}
    std::array<float, 4> sample(float, float, float, float) const override {
      return {0.5f, 0.25f, 1, 1};
    }
    uint64_t bytes() const override { return bytes_; }

   private:
    uint64_t bytes_;
  };
  Status decode(std::string_view data, std::string_view, uint64_t max_bytes,
                std::shared_ptr<const Texture>* out) const override {
    if (data.size() < 8) return {StatusCode::kInvalidArgument, "truncated header"};
    uint32_t w = 0, h = 0;
    std::memcpy(&w, data.data(), 4);
    std::memcpy(&h, data.data() + 4, 4);
    if (w == 0 || h == 0) return {StatusCode::kInvalidArgument, "the image is 0x0"};
    const uint64_t bytes = uint64_t(w) * h * 16;
    if (bytes > max_bytes)
      return {StatusCode::kResourceExhausted, std::to_string(w) + "x" + std::to_string(h) +
                                                  " texels exceed the " +
                                                  std::to_string(max_bytes) + " bytes left"};
    ++decodes;
    *out = std::make_shared<Flat>(bytes);
    return Status::Ok();
  }
  mutable std::atomic<int> decodes{0};
};

std::string fake_image(uint32_t w, uint32_t h) {
  std::string bytes(8, '\0');
  std::memcpy(bytes.data(), &w, 4);
  std::memcpy(bytes.data() + 4, &h, 4);
  return bytes;
}

TEST(AttributeSceneGate, InlineTexturesAreDecodedWithinTheBudgetLeftAndCountedInTheScene) {
  v1::Scene message = wire::to_proto(attributed_scene());
  v1::Image* image = message.mutable_materials(1)->mutable_base_color_texture();
  image->set_format("png");
  image->set_data(fake_image(4, 4));
  wire::SceneData data;
  // No decoder (this server's state until io's textures are wired): refused, saying so.
  Status s = gate(message, &data);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("scene.materials[1].base_color_texture: this server does not decode"),
            std::string::npos)
      << s.message();

  FakeDecoder decoder;
  wire::SceneLimits limits;
  limits.textures = &decoder;
  limits.memory_budget = 64u << 20;
  ASSERT_TRUE(gate(message, &data, limits).ok());
  ASSERT_TRUE(data.scene.materials[1].base_color_texture);
  EXPECT_EQ(data.scene.materials[1].base_color_texture->sample(0, 0, 0, 0)[1], 0.25f);
  wire::SceneData untextured;
  ASSERT_TRUE(gate(wire::to_proto(attributed_scene()), &untextured).ok());
  EXPECT_EQ(data.bytes, untextured.bytes + 4 * 4 * 16) << "the texture's bytes are the scene's";
  EXPECT_EQ(decoder.decodes, 1);

  // Absurd or broken images: refused naming the field, nothing decoded.
  for (auto [w, h, code, text] :
       {std::tuple{65536u, 65536u, StatusCode::kResourceExhausted, "65536x65536 texels exceed"},
        std::tuple{0u, 16u, StatusCode::kInvalidArgument, "the image is 0x0"}}) {
    image->set_data(fake_image(w, h));
    s = gate(message, &data, limits);
    EXPECT_EQ(s.code(), code) << s.message();
    EXPECT_NE(s.message().find(std::string("scene.materials[1].base_color_texture.data: ") + text),
              std::string::npos)
        << s.message();
  }
  image->set_data("abc");
  s = gate(message, &data, limits);
  EXPECT_NE(s.message().find("scene.materials[1].base_color_texture.data: truncated header"),
            std::string::npos)
      << s.message();
  // Two textures share one budget: the second gets only what the first left.
  image->set_data(fake_image(1024, 1024));  // 16 MiB
  *message.mutable_materials(2)->mutable_base_color_texture() = *image;
  limits.memory_budget = 24u << 20;
  s = gate(message, &data, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.message();
  EXPECT_NE(s.message().find("scene.materials[2].base_color_texture.data"), std::string::npos)
      << s.message();
  EXPECT_EQ(decoder.decodes, 2) << "the first decoded, the second refused from its header";
}

}  // namespace
}  // namespace topovox
