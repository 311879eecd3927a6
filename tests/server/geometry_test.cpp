// Every geometry kind through a real gRPC server on 127.0.0.1: a JSON scene with analytic
// primitives, 1D curves, tubes, a subdivision surface and instances gives remotely exactly the
// local engine's result (mixed dimensions included); instances are placed by the server as the
// JSON reader does; bad input of every kind is refused naming the proto field, and the server
// goes on serving.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "server/geometry_scene.h"
#include "support/scratch_dir.h"
#include "support/service_client.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/scene_io.h"
#include "topovox/service/server.h"
#include "topovox/voxelize.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

class Geometry : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::make_unique<test::ScratchDir>("geometry");
    test::write_text(dir_->file("tet.off"), test::kInstancedOff);
    scene_ = io::parse_scene(test::kMixedScene, dir_->path().string(), "mixed.json");
  }
  void start(const service::ServerConfig& config = test::server_config()) {
    server_ = std::make_unique<service::Server>(config);
    stub_ = test::voxelizer_stub(server_->port());
  }
  static v1::VoxelizeRequest request(const v1::Scene& scene, int64_t resolution,
                                     const std::string& target) {
    v1::VoxelizeRequest r;
    *r.mutable_scene() = scene;
    r.mutable_grid()->set_resolution(resolution);
    r.set_target(target);
    r.mutable_options()->set_tile_size(32);  // several tiles, so that tile order is checked
    return r;
  }
  static VoxelSet local(const Scene& scene, int64_t resolution, Target target, bool fill = false,
                        VoxelizeStats* stats = nullptr) {
    GridSpec spec;
    spec.resolution = resolution;
    VoxelizeOptions o;
    o.target = target;
    o.fill = fill;
    o.threads = 2;
    o.tile_size = 32;
    return voxelize(scene, make_grid(spec, scene_bounds(scene)), o, stats);
  }
  // A small good request must still be served.
  void expect_still_serving() {
    const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
    const test::RemoteResult r =
        test::voxelize_remote(*stub_, request(wire::scene_to_proto({box}), 16, "crosshair"));
    EXPECT_TRUE(r.status.ok()) << r.status.error_message();
    EXPECT_GT(r.voxels.voxel_count(), 0u);
  }

  std::unique_ptr<test::ScratchDir> dir_;
  Scene scene_;
  std::unique_ptr<service::Server> server_;
  std::unique_ptr<v1::Voxelizer::Stub> stub_;
};

TEST_F(Geometry, TheSceneHasEveryKind) {
  // The fixture's scene is what the tests below claim it is.
  EXPECT_EQ(scene_.analytic.size(), 5u);
  ASSERT_EQ(scene_.curves.size(), 3u);
  EXPECT_EQ(scene_.curves[0].dimension, Dimension::kCurve);
  EXPECT_EQ(scene_.curves[1].dimension, Dimension::kAuto);
  EXPECT_EQ(scene_.curves[2].dimension, Dimension::kSurface);
  EXPECT_EQ(scene_.subdivision.size(), 1u);
  EXPECT_EQ(scene_.prototypes.size(), 1u);  // one mesh file ...
  EXPECT_EQ(scene_.instances.size(), 3u);   // ... placed three times
}

TEST_F(Geometry, RemoteResultEqualsLocalForEveryKindAndMixedDimensions) {
  start();
  const v1::Scene wire = wire::to_proto(scene_);
  struct Case {
    const char* target;
    Target local_target;
    bool fill;
    int64_t resolution;
  };
  // crosshair: surfaces + tubes, the 1D hair and wire with sheets, united (the mixed case);
  // tunnel-free-26: the 1D parts with faces; edges at another resolution.
  const Case cases[] = {{"crosshair", Target::kCrosshair, false, 96},
                        {"tunnel-free-26", Target::kTunnelFree26, false, 80},
                        {"edges", Target::kEdges, false, 71}};
  for (const Case& c : cases) {
    const std::string what =
        std::string(c.target) + (c.fill ? " + fill" : "") + " at " + std::to_string(c.resolution);
    VoxelizeStats stats;
    const VoxelSet expected = local(scene_, c.resolution, c.local_target, c.fill, &stats);
    EXPECT_NE(stats.dimensions.find("as 1D"), std::string::npos)
        << what << ": " << stats.dimensions << " (the scene must be mixed for this test)";
    v1::VoxelizeRequest req = request(wire, c.resolution, c.target);
    req.mutable_options()->set_fill(c.fill);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << what << ": " << r.status.error_message();
    EXPECT_TRUE(r.decode_error.empty()) << r.decode_error;
    ASSERT_GT(expected.voxel_count(), 1000u) << what;
    test::expect_same_result(expected, r.voxels, what);
    EXPECT_EQ(r.summary.dimensions(), stats.dimensions) << what;
  }
  // Fill: the engine refuses it for subdivision surfaces and tubes, remotely as locally...
  {
    v1::VoxelizeRequest req = request(wire, 64, "crosshair");
    req.mutable_options()->set_fill(true);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(r.status.error_message().find("subdivision surfaces and curve tubes"),
              std::string::npos)
        << r.status.error_message();
  }
  // ... and fills the closed analytic primitives and the instanced tetrahedra.
  {
    Scene solids;
    solids.analytic = scene_.analytic;
    solids.meshes = scene_.meshes;
    v1::VoxelizeRequest req = request(wire::to_proto(solids), 64, "crosshair");
    req.mutable_options()->set_fill(true);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    const VoxelSet expected = local(solids, 64, Target::kCrosshair, true);
    EXPECT_GT(expected.voxel_count(), local(solids, 64, Target::kCrosshair).voxel_count());
    test::expect_same_result(expected, r.voxels, "crosshair + fill");
  }
  // The 1D targets on the curves alone: sheets and faces.
  Scene curves;
  curves.curves = scene_.curves;
  for (auto [name, target] : {std::pair{"sheets", Target::kSheets}, {"faces", Target::kFaces}}) {
    const VoxelSet expected = local(curves, 90, target);
    const test::RemoteResult r =
        test::voxelize_remote(*stub_, request(wire::to_proto(curves), 90, name));
    ASSERT_TRUE(r.status.ok()) << name << ": " << r.status.error_message();
    ASSERT_GT(expected.voxel_count(), 100u) << name;
    test::expect_same_result(expected, r.voxels, name);
  }
  // Uploaded and voxelized by id: the same result; the id covers every kind (changing only a
  // curve's radius, or only the analytic transform, gives another id).
  std::string id, id_radius, id_transform;
  ASSERT_TRUE(test::upload_scene(*stub_, wire.SerializeAsString(), 1000, &id).ok());
  v1::Scene other = wire;
  other.mutable_curves(2)->set_points(3, 0.11f);
  ASSERT_TRUE(test::upload_scene(*stub_, other.SerializeAsString(), 1000, &id_radius).ok());
  other = wire;
  other.mutable_analytic(1)->mutable_transform()->set_m(1, 0.31);
  ASSERT_TRUE(test::upload_scene(*stub_, other.SerializeAsString(), 1000, &id_transform).ok());
  EXPECT_NE(id, id_radius);
  EXPECT_NE(id, id_transform);
  EXPECT_NE(id_radius, id_transform);
  v1::VoxelizeRequest by_id = request(wire, 96, "crosshair");
  by_id.set_scene_id(id);
  const test::RemoteResult r = test::voxelize_remote(*stub_, by_id);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  test::expect_same_result(local(scene_, 96, Target::kCrosshair), r.voxels, "by id");
}

TEST_F(Geometry, InstancesArePlacedByTheServerAsTheJsonReaderDoes) {
  // The scene's three instances as one prototype mesh + transforms on the wire.
  const Mesh tet = io::load_mesh(dir_->file("tet.off"));
  const Scene json = io::parse_scene(
      R"({"geometry": [{"type": "instances", "path": "tet.off", "transforms": [
           {"translate": [1.2, -0.4, 0.8]}, {"translate": [-0.8, 0.5, 0.9], "scale": 0.8},
           [0, -1, 0, -0.2,  1, 0, 0, -0.6,  0, 0, 1, 0.9]]}]})",
      dir_->path().string(), "inst.json");
  v1::Scene wire = wire::scene_to_proto({tet});
  // A prototype's own transform is not applied to its instances (nor is it placed itself).
  for (int k = 0; k < 12; ++k) wire.mutable_meshes(0)->mutable_transform()->add_m(k % 5 + 1);
  v1::Instances* in = wire.add_instances();
  in->set_mesh(0);
  for (size_t k = 0; k < json.instances.size(); ++k) in->add_transforms();
  // The JSON reader's transforms, recovered exactly: the image of the origin and the axes.
  const double m0[12] = {1, 0, 0, 1.2, 0, 1, 0, -0.4, 0, 0, 1, 0.8};
  const double m1[12] = {0.8, 0, 0, -0.8, 0, 0.8, 0, 0.5, 0, 0, 0.8, 0.9};
  const double m2[12] = {0, -1, 0, -0.2, 1, 0, 0, -0.6, 0, 0, 1, 0.9};
  const double* ms[3] = {m0, m1, m2};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 12; ++k) in->mutable_transforms(i)->add_m(ms[i][k]);
  wire::SceneData data;
  ASSERT_TRUE(wire::scene_from_proto(wire, 1000, &data).ok());
  EXPECT_TRUE(data.scene.meshes.empty()) << "the prototype itself is not placed";
  ASSERT_EQ(data.scene.instances.size(), json.instances.size());
  const std::vector<Mesh> got = scene_meshes(data.scene), want = scene_meshes(json);
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].positions, want[k].positions) << "instance " << k;
    EXPECT_EQ(got[k].triangles, want[k].triangles) << "instance " << k;
  }
  // Through the server: the same voxels as the JSON scene locally.
  start();
  const test::RemoteResult r = test::voxelize_remote(*stub_, request(wire, 40, "crosshair"));
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  test::expect_same_result(local(json, 40, Target::kCrosshair), r.voxels, "instances");
  // Instanced copies count against the limit before they are made.
  service::ServerConfig c = test::server_config();
  c.max_triangles = 100;
  start(c);
  v1::Scene many = wire::scene_to_proto({tet});
  v1::Instances* lots = many.add_instances();
  for (int k = 0; k < 30; ++k) lots->add_transforms();  // 30 x 4 triangles > 100
  const test::RemoteResult over = test::voxelize_remote(*stub_, request(many, 16, "crosshair"));
  EXPECT_EQ(over.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.status.error_message().find("instanced"), std::string::npos)
      << over.status.error_message();
  // A prototype with few triangles but many vertices: the copies' vertices are counted too.
  v1::Scene wide = wire::scene_to_proto({tet});
  for (int k = 0; k < 3 * 200; ++k) wide.mutable_meshes(0)->add_positions(0.25f);
  v1::Instances* some = wide.add_instances();
  for (int k = 0; k < 2; ++k) some->add_transforms();  // 8 triangles, 2 * 204 vertices > 100
  const test::RemoteResult wide_r = test::voxelize_remote(*stub_, request(wide, 16, "crosshair"));
  EXPECT_EQ(wide_r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(wide_r.status.error_message().find("instanced vertices"), std::string::npos)
      << wide_r.status.error_message();
  expect_still_serving();
}

TEST_F(Geometry, BadInputOfEveryKindIsRefusedNamingTheFieldAndTheServerGoesOn) {
  start();
  const v1::Scene good = wire::to_proto(scene_);
  // The wire scene's layout: analytic 0 sphere, 1 torus; curves 0 hair (bezier), 1 wire, 2 rope;
  // subdivision 0 the cage; meshes 0..2 the instanced copies.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  struct Case {
    const char* name;
    std::function<void(v1::Scene&)> spoil;
    grpc::StatusCode code;
    std::string field;
  };
  const Case cases[] = {
      {"NaN control point", [&](v1::Scene& s) { s.mutable_curves(0)->set_points(9, nan); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[0].points[2] is not finite"},
      {"segment out of range", [](v1::Scene& s) { s.mutable_curves(1)->add_segments(7); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[1].segments[2] = 7"},
      {"no segments", [](v1::Scene& s) { s.mutable_curves(2)->clear_segments(); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[2]: has no segments"},
      {"negative curve radius", [](v1::Scene& s) { s.mutable_curves(2)->set_points(7, -0.1f); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[2].points[1].radius is negative"},
      {"ragged points", [](v1::Scene& s) { s.mutable_curves(0)->add_points(1); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[0].points"},
      {"unknown basis", [](v1::Scene& s) { s.mutable_curves(0)->set_basis(v1::CurveBasis(42)); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[0].basis = 42"},
      {"missing basis",
       [](v1::Scene& s) { s.mutable_curves(0)->set_basis(v1::CURVE_BASIS_UNSPECIFIED); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[0].basis is required"},
      {"hermite without tangents",
       [](v1::Scene& s) { s.mutable_curves(1)->set_basis(v1::CURVE_BASIS_HERMITE); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[1].tangents"},
      {"unknown curve dimension",
       [](v1::Scene& s) { s.mutable_curves(0)->set_effective_dimension(v1::Dimension(3)); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.curves[0].effective_dimension = 3"},
      {"unknown mesh dimension",
       [](v1::Scene& s) { s.mutable_meshes(0)->set_effective_dimension(v1::Dimension(-1)); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.meshes[0].effective_dimension = -1"},
      {"singular analytic transform",
       [](v1::Scene& s) {
         v1::Transform* t = s.mutable_analytic(1)->mutable_transform();
         for (int k = 0; k < 4; ++k) t->set_m(4 + k, 2 * t->m(k));  // row 1 = 2 * row 0
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[1].transform is not invertible"},
      {"infinite analytic transform",
       [](v1::Scene& s) {
         s.mutable_analytic(0)->mutable_transform()->set_m(3,
                                                           std::numeric_limits<double>::infinity());
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[0].transform.m[3] is not finite"},
      {"short analytic transform",
       [](v1::Scene& s) { s.mutable_analytic(0)->mutable_transform()->add_m(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[0].transform.m: has 13 values"},
      {"non-positive radius", [](v1::Scene& s) { s.mutable_analytic(0)->set_a(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[0].a = 0"},
      {"negative tube radius", [](v1::Scene& s) { s.mutable_analytic(1)->set_b(-0.1); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[1].b = -0.1"},
      {"torus tube over its ring", [](v1::Scene& s) { s.mutable_analytic(1)->set_b(0.6); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[1].b (tube radius)"},
      {"NaN analytic parameter", [](v1::Scene& s) { s.mutable_analytic(2)->set_a(std::nan("")); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[2].a = "},
      {"unknown analytic kind",
       [](v1::Scene& s) { s.mutable_analytic(0)->set_kind(v1::AnalyticKind(99)); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[0].kind = 99"},
      {"missing analytic kind",
       [](v1::Scene& s) { s.mutable_analytic(3)->set_kind(v1::ANALYTIC_KIND_UNSPECIFIED); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.analytic[3].kind is required"},
      {"subdivision index out of range",
       [](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_indices(5, 999); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].indices[5] = 999"},
      {"subdivision face of two vertices",
       [](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_face_sizes(0, 2); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].face_sizes[0] = 2"},
      {"subdivision NaN vertex",
       [&](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_positions(4, nan); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].positions[1]"},
      {"negative crease weight",
       [](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_crease_weights(1, -1); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].crease_weights[1]"},
      {"subdivision level zero",
       [](v1::Scene& s) { s.mutable_subdivision_surfaces(0)->set_level_per_voxel(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].level_per_voxel"},
      {"unknown boundary",
       [](v1::Scene& s) {
         s.mutable_subdivision_surfaces(0)->set_boundary(v1::SubdivisionBoundary(9));
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.subdivision_surfaces[0].boundary = 9"},
      // (The good scene places its prototype with instances[0]: the spoiled entry replaces it.)
      {"instance of a missing mesh",
       [](v1::Scene& s) {
         s.clear_instances();
         v1::Instances* in = s.add_instances();
         in->set_mesh(7);
         in->add_transforms();
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.instances[0].mesh = 7"},
      {"instance without transforms",
       [](v1::Scene& s) {
         s.clear_instances();
         s.add_instances()->set_mesh(0);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.instances[0].transforms"},
      {"instance transform of 5 values",
       [](v1::Scene& s) {
         s.clear_instances();
         v1::Instances* in = s.add_instances();
         in->add_transforms();
         for (int k = 0; k < 5; ++k) in->add_transforms()->add_m(1);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.instances[0].transforms[1].m: has 1 values"},
      {"cover on analytic primitives", nullptr, grpc::StatusCode::INVALID_ARGUMENT, "cover"},
  };
  for (const Case& c : cases) {
    v1::Scene s = good;
    if (c.spoil) c.spoil(s);
    v1::VoxelizeRequest req = request(s, 32, c.spoil ? "crosshair" : "cover");
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    EXPECT_EQ(r.status.error_code(), c.code) << c.name << ": " << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.field), std::string::npos)
        << c.name << ": '" << r.status.error_message() << "' does not name " << c.field;
    EXPECT_EQ(r.chunks, 0u) << c.name;
    // The same bytes uploaded are refused by the same gate.
    if (c.spoil) {
      std::string id;
      const grpc::Status u = test::upload_scene(*stub_, s.SerializeAsString(), 4096, &id);
      EXPECT_EQ(u.error_code(), c.code) << c.name << " (upload): " << u.error_message();
      EXPECT_NE(u.error_message().find(c.field), std::string::npos) << u.error_message();
    }
    expect_still_serving();
  }
  EXPECT_EQ(server_->stats().cached_scenes, 0u);
}

TEST_F(Geometry, AnOldMeshOnlyRequestIsServedAsBefore) {
  start();
  // The bytes a client of the previous proto sends (field 1 only, TriangleMesh fields 1-5) parse
  // into a scene with auto-dimension meshes, and give the local mesh result.
  const Mesh torus = test::make_torus(1, 0.3, {0, 0, 0});
  const v1::Scene wire = wire::scene_to_proto({torus});
  EXPECT_EQ(wire.meshes(0).effective_dimension(), v1::DIMENSION_AUTO);
  const test::RemoteResult r = test::voxelize_remote(*stub_, request(wire, 50, "crosshair"));
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  GridSpec spec;
  spec.resolution = 50;
  VoxelizeOptions o;
  o.tile_size = 32;
  test::expect_same_result(voxelize({torus}, make_grid(spec, referenced_bounds(torus)), o),
                           r.voxels, "old mesh-only request");
}

}  // namespace
}  // namespace topovox
