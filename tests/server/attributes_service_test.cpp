// Attributes through a real gRPC server on 127.0.0.1 (in this process): the remote attributes
// equal a local voxelize's voxel for voxel (meshes with face materials and colours, instances
// with overrides, analytic primitives; inline and by id), a request without attributes streams
// none, and bad attribute input is INVALID_ARGUMENT naming the field with the server still
// serving a small request afterwards.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "support/service_client.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"
#include "topovox/voxelize.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/job.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

// Three materials; a box with vertex colours and a material per face, an octahedron placed
// twice (once with an override), a sphere of its own material.
Scene labelled_scene() {
  Scene scene;
  for (auto [name, rgba] : {std::pair{"white", std::array<float, 4>{1, 1, 1, 1}},
                            std::pair{"red", std::array<float, 4>{0.8f, 0.1f, 0.1f, 1}},
                            std::pair{"blue", std::array<float, 4>{0.1f, 0.2f, 0.9f, 0.5f}}}) {
    Material m;
    m.name = name;
    m.base_color = rgba;
    scene.materials.push_back(m);
  }
  Mesh box = test::make_box({0, 0, 0}, {2, 1.5, 1});
  for (size_t v = 0; v < box.vertex_count(); ++v)
    box.colors.insert(box.colors.end(), {float(v % 2), float(v % 3) / 2, 1, 1});
  for (size_t f = 0; f < box.triangle_count(); ++f) box.face_materials.push_back(uint32_t(f % 3));
  scene.meshes.push_back(box);
  scene.prototypes.push_back(test::make_octahedron(0.6, {0, 0, 0}));
  scene.prototypes[0].material = 1;
  scene.instances = {{0, Affine::translation({3, 0.5, 0.5}), std::nullopt},
                     {0, Affine::translation({-1, 0.5, 0.5}), 2}};
  Analytic sphere;
  sphere.material = 2;
  sphere.a = 0.5;
  sphere.transform = Affine::translation({1, 3, 0.5});
  scene.analytic.push_back(sphere);
  return scene;
}

AttributeSet every_attribute() {
  return {true, true, true, true};
}

// The same job remotely and locally: Embree engine, 16-voxel tiles, the given attributes.
VoxelizeOptions options_for(const AttributeSet& want) {
  VoxelizeOptions o;
  o.attributes = want;
  o.tile_size = 16;
  o.engine = EngineKind::kEmbree;
  o.threads = 2;  // the server's own count; not sent
  return o;
}

GridSpec resolution_spec(int resolution) {
  GridSpec spec;
  spec.resolution = resolution;
  return spec;
}

v1::VoxelizeRequest request_for(const Scene& scene, int resolution, const AttributeSet& want) {
  v1::VoxelizeRequest r = wire::request_to_proto(resolution_spec(resolution), options_for(want));
  *r.mutable_scene() = wire::to_proto(scene);
  return r;
}

VoxelSet local_result(const Scene& scene, int resolution, const AttributeSet& want) {
  return voxelize(scene, make_grid(resolution_spec(resolution), scene_bounds(scene)),
                  options_for(want));
}

void expect_same_attributes(const VoxelSet& local, const VoxelSet& remote,
                            const std::string& what) {
  test::expect_same_result(local, remote, what);
  ASSERT_EQ(local.tiles().size(), remote.tiles().size());
  for (size_t t = 0; t < local.tiles().size(); ++t) {
    const TileAttributes &a = local.tiles()[t].attributes, &b = remote.tiles()[t].attributes;
    ASSERT_EQ(a.color, b.color) << what << " tile " << t;
    ASSERT_EQ(a.material, b.material) << what << " tile " << t;
    ASSERT_EQ(a.normal, b.normal) << what << " tile " << t;
    ASSERT_EQ(a.geometry, b.geometry) << what << " tile " << t;
    ASSERT_EQ(a.primitive, b.primitive) << what << " tile " << t;
  }
}

class ServiceAttributes : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<service::Server>(test::server_config());
    stub_ = test::voxelizer_stub(server_->port());
  }
  std::unique_ptr<service::Server> server_;
  std::unique_ptr<v1::Voxelizer::Stub> stub_;
};

TEST_F(ServiceAttributes, RemoteAttributesEqualLocalVoxelForVoxelInlineAndById) {
  const Scene scene = labelled_scene();
  const VoxelSet local = local_result(scene, 40, every_attribute());
  ASSERT_FALSE(local.tiles().empty());
  ASSERT_FALSE(local.tiles()[0].attributes.empty());
  test::RemoteResult r = test::voxelize_remote(*stub_, request_for(scene, 40, every_attribute()));
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_TRUE(r.decode_error.empty()) << r.decode_error;
  EXPECT_EQ(r.header.attributes_size(), 4);
  expect_same_attributes(local, r.voxels, "inline");

  // By id: the cached scene keeps its materials; a subset of the attributes, small chunks.
  v1::VoxelizeRequest by_id = request_for(scene, 40, {true, false, true, false});
  const std::string bytes = by_id.scene().SerializeAsString();
  std::string id;
  ASSERT_TRUE(test::upload_scene(*stub_, bytes, 100, &id).ok());
  by_id.set_scene_id(id);
  by_id.mutable_options()->set_max_chunk_bytes(500);
  r = test::voxelize_remote(*stub_, by_id);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  expect_same_attributes(local_result(scene, 40, {true, false, true, false}), r.voxels, "by id");
}

// A textured model: the client sends its texture inline (to_proto with textures), the server
// decodes it within the job's budget, and every voxel's colour equals the local run's.
TEST_F(ServiceAttributes, InlineTexturesAreDecodedByTheServerAndGiveTheLocalColours) {
  const std::string model = "/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf";
  if (!std::filesystem::exists(model))
    GTEST_SKIP() << "assimp-testmodels is not installed (scripts/install-deps.sh installs it)";
  io::MeshImport imported = io::import_mesh(model);
  Scene scene;
  scene.meshes.push_back(std::move(imported.mesh));
  scene.materials = std::move(imported.materials);
  const AttributeSet color{true, false, false, false};
  v1::VoxelizeRequest request = request_for(scene, 32, color);
  *request.mutable_scene() = wire::to_proto(scene, true);
  size_t inline_textures = 0;
  for (const v1::Material& m : request.scene().materials())
    inline_textures += m.base_color_texture().data().empty() ? 0 : 1;
  ASSERT_GT(inline_textures, 0u) << "the texture was not sent";
  const VoxelSet local = local_result(scene, 32, color);
  const test::RemoteResult r = test::voxelize_remote(*stub_, request);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  expect_same_attributes(local, r.voxels, "textured");
  std::set<uint32_t> colours;
  for (const TileBricks& t : r.voxels.tiles())
    colours.insert(t.attributes.color.begin(), t.attributes.color.end());
  EXPECT_GT(colours.size(), 20u) << "the texture's colours did not reach the voxels";

  // The same texture cut short: a client's broken image is an error naming the field (with the
  // decoder's reason, not the local fallback's wording), and the server goes on.
  v1::VoxelizeRequest broken = request;
  for (int i = 0; i < broken.scene().materials_size(); ++i) {
    std::string* data =
        broken.mutable_scene()->mutable_materials(i)->mutable_base_color_texture()->mutable_data();
    if (data->empty()) continue;
    data->resize(data->size() / 2);
    const test::RemoteResult b = test::voxelize_remote(*stub_, broken);
    EXPECT_EQ(b.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    const std::string field = "scene.materials[" + std::to_string(i) + "].base_color_texture";
    EXPECT_NE(b.status.error_message().find(field), std::string::npos) << b.status.error_message();
    EXPECT_NE(b.status.error_message().find("cannot"), std::string::npos)
        << b.status.error_message();
    EXPECT_EQ(b.status.error_message().find("base colour is used"), std::string::npos)
        << b.status.error_message();
    break;
  }
  EXPECT_TRUE(test::voxelize_remote(*stub_, request).status.ok());
}

TEST_F(ServiceAttributes, ARequestWithoutAttributesStreamsNoAttributeBytesAndTheSameVoxels) {
  const Scene scene = labelled_scene();
  v1::VoxelizeRequest request = request_for(scene, 32, {});
  request.mutable_options()->set_max_chunk_bytes(300);
  const test::RemoteResult r = test::voxelize_remote(*stub_, request);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.header.attributes_size(), 0);
  for (const TileBricks& t : r.voxels.tiles()) EXPECT_TRUE(t.attributes.empty());
  EXPECT_LE(r.largest_chunk_payload, 300u) << "the one-bit byte bound, as before";
  test::expect_same_result(local_result(scene, 32, {}), r.voxels, "no attributes");
}

TEST_F(ServiceAttributes, BadAttributeInputIsInvalidArgumentNamingTheFieldAndTheServerGoesOn) {
  const v1::VoxelizeRequest good = request_for(labelled_scene(), 24, {});
  struct Case {
    const char* expect;
    std::function<void(v1::VoxelizeRequest&)> breaks;
  };
  const std::vector<Case> cases = {
      {"options.attributes[1]: ATTRIBUTE_NORMAL is repeated",
       [](v1::VoxelizeRequest& r) {
         r.mutable_options()->add_attributes(v1::ATTRIBUTE_NORMAL);
         r.mutable_options()->add_attributes(v1::ATTRIBUTE_NORMAL);
       }},
      {"options.attributes[0] = 12 is not a known attribute",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->add_attributes(v1::Attribute(12)); }},
      {"scene.meshes[0].colors: has 31 values; give 0 or 32 (4 per vertex)",
       [](v1::VoxelizeRequest& r) {
         r.mutable_scene()->mutable_meshes(0)->mutable_colors()->RemoveLast();
       }},
      {"scene.meshes[0].uvs: has 3 values; give 0 or 16 (2 per vertex)",
       [](v1::VoxelizeRequest& r) {
         for (float u : {0.f, 1.f, 0.5f}) r.mutable_scene()->mutable_meshes(0)->add_uvs(u);
       }},
      {"scene.meshes[0].face_materials[7] = 3 is out of range (3 materials)",
       [](v1::VoxelizeRequest& r) {
         r.mutable_scene()->mutable_meshes(0)->set_face_materials(7, 3);
       }},
      {"scene.instances[1].material = 5 is out of range (3 materials)",
       [](v1::VoxelizeRequest& r) { r.mutable_scene()->mutable_instances(1)->set_material(5); }},
      {"scene.analytic[0].material = 3 is out of range",
       [](v1::VoxelizeRequest& r) { r.mutable_scene()->mutable_analytic(0)->set_material(3); }},
      {"scene.materials[1].base_color[3] = -1.000000 is not in [0, 1]",
       [](v1::VoxelizeRequest& r) {
         r.mutable_scene()->mutable_materials(1)->set_base_color(3, -1);
       }},
      {"scene.materials[0].base_color_texture.data: cannot read the image",
       [](v1::VoxelizeRequest& r) {
         v1::Image* image = r.mutable_scene()->mutable_materials(0)->mutable_base_color_texture();
         image->set_format("png");
         image->set_data(std::string(64, 'x'));  // not a PNG: refused by the decoder
       }},
  };
  for (const Case& c : cases) {
    v1::VoxelizeRequest bad = good;
    c.breaks(bad);
    const test::RemoteResult r = test::voxelize_remote(*stub_, bad);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.expect << ": " << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.expect), std::string::npos)
        << r.status.error_message();
    // The same scene by upload is refused by the same gate.
    if (bad.scene().materials_size() > 0 && bad.options().attributes_size() == 0) {
      std::string id;
      const grpc::Status up =
          test::upload_scene(*stub_, bad.scene().SerializeAsString(), 1 << 20, &id);
      EXPECT_EQ(up.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.expect;
      EXPECT_NE(up.error_message().find(c.expect), std::string::npos) << up.error_message();
    }
    const test::RemoteResult after = test::voxelize_remote(*stub_, good);
    ASSERT_TRUE(after.status.ok()) << "after " << c.expect << ": " << after.status.error_message();
    EXPECT_GT(after.voxels.voxel_count(), 0u);
  }
}

// Nested spheres, the outer one opened at the bottom: under the generalized rule (and auto) the
// interior labels come from each sphere's own generalized winding number, the same remotely.
TEST_F(ServiceAttributes, GeneralizedInteriorLabelsAreTheLocalOnes) {
  Scene scene;
  scene.materials.resize(3);
  const Mesh outer = test::make_sphere(1, {0, 0, 0}, 32, 16);
  Mesh opened = outer;
  opened.triangles.resize(opened.triangles.size() - 3 * 32);  // the bottom cap
  opened.material = 1;
  scene.meshes = {opened, test::make_sphere(0.5, {0, 0, 0.1}, 32, 16)};
  scene.meshes[1].material = 2;
  for (InsideRule rule : {InsideRule::kGeneralized, InsideRule::kAuto}) {
    VoxelizeOptions o = options_for(every_attribute());
    o.engine = EngineKind::kAuto;
    o.target = Target::kCenter;
    o.inside = rule;
    const VoxelSet local = voxelize(scene, make_grid(resolution_spec(40), scene_bounds(scene)), o);
    ASSERT_GT(local.voxel_count(), 10000u);
    v1::VoxelizeRequest req = wire::request_to_proto(resolution_spec(40), o);
    *req.mutable_scene() = wire::to_proto(scene);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    expect_same_attributes(local, r.voxels, inside_name(rule));
    // Both materials label interior voxels.
    std::set<uint32_t> materials;
    for (const TileBricks& t : local.tiles())
      materials.insert(t.attributes.material.begin(), t.attributes.material.end());
    EXPECT_TRUE(materials.count(1) && materials.count(2));
  }
}

}  // namespace
}  // namespace topovox
