// The Voxelizer service through a real gRPC server on 127.0.0.1 (ephemeral port, in this
// process so that the tests can read the server's own job accounting): remote results equal
// local ones, bad input is refused naming the field, limits, cancellation, deadlines,
// backpressure and concurrency.
#include "topovox/service/server.h"

#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "support/service_client.h"
#include "support/test_meshes.h"
#include "topovox/voxelize.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/job.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

using Clock = std::chrono::steady_clock;
using service::ServerConfig;

v1::VoxelizeRequest request_for(const Mesh& mesh, int64_t resolution,
                                const std::string& target = "crosshair") {
  v1::VoxelizeRequest r;
  *r.mutable_scene() = wire::scene_to_proto({mesh});
  r.mutable_grid()->set_resolution(resolution);
  r.set_target(target);
  return r;
}

VoxelSet local_result(const Mesh& mesh, int64_t resolution, Target target, bool fill = false,
                      int tile = 128) {
  GridSpec spec;
  spec.resolution = resolution;
  VoxelizeOptions o;
  o.target = target;
  o.fill = fill;
  o.threads = 2;
  o.tile_size = tile;
  return voxelize({mesh}, make_grid(spec, referenced_bounds(mesh)), o);
}

using test::wait_for_job_end;

// A job that runs for several seconds unless stopped (about 3 s on 2 cores in Release):
// tunnel-free-26 with short per-voxel rays at 768.
v1::VoxelizeRequest long_request(const Mesh& bunny) {
  v1::VoxelizeRequest r = request_for(bunny, 768, "tunnel-free-26");
  r.mutable_options()->set_rays(v1::RAYS_SHORT);
  r.mutable_options()->set_tile_size(32);  // many tiles: chunks and cancel checks come early
  return r;
}

class Service : public ::testing::Test {
 protected:
  void start(const ServerConfig& config = test::server_config()) {
    server_ = std::make_unique<service::Server>(config);
    stub_ = test::voxelizer_stub(server_->port());
  }
  void SetUp() override { start(); }
  // The server still serves a good request after a bad one.
  void expect_still_serving() {
    const Mesh box = test::make_box({0, 0, 0}, {1, 2, 3});
    const test::RemoteResult r = test::voxelize_remote(*stub_, request_for(box, 16));
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    test::expect_same_result(local_result(box, 16, Target::kCrosshair), r.voxels, "after");
  }
  std::unique_ptr<service::Server> server_;
  std::unique_ptr<v1::Voxelizer::Stub> stub_;
};

TEST_F(Service, RemoteResultEqualsLocalTileByTileForSeveralMeshesTargetsAndResolutions) {
  struct Case {
    std::string mesh;
    int64_t resolution;
    Target target;
    bool fill;
  };
  const Case cases[] = {
      {"bunny00", 200, Target::kCrosshair, false},    {"bunny00", 96, Target::kFoam, false},
      {"fandisk", 128, Target::kTunnelFree26, false}, {"fandisk", 64, Target::kCover, false},
      {"elephant", 100, Target::kCenter, false},      {"femur", 80, Target::kCrosshair, true},
  };
  for (const Case& c : cases) {
    const Mesh mesh = test::load_cgal_mesh(c.mesh);
    v1::VoxelizeRequest req =
        request_for(mesh, c.resolution, std::string(target_info(c.target).name));
    req.mutable_options()->set_fill(c.fill);
    req.mutable_options()->set_max_chunk_bytes(1 << 10);  // several chunks per tile
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    const std::string what = c.mesh + " at " + std::to_string(c.resolution) + " " +
                             std::string(target_info(c.target).name);
    ASSERT_TRUE(r.status.ok()) << what << ": " << r.status.error_message();
    EXPECT_EQ(r.decode_error, "") << what;
    test::expect_same_result(local_result(mesh, c.resolution, c.target, c.fill), r.voxels, what);
    EXPECT_EQ(r.summary.voxels(), r.voxels.voxel_count()) << what;
    EXPECT_EQ(r.summary.bricks(), r.voxels.brick_count()) << what;
    EXPECT_EQ(r.summary.chunks(), r.chunks) << what;
    EXPECT_LE(r.largest_chunk_payload, size_t(1 << 10)) << what << ": a chunk over its bound";
    EXPECT_GT(r.chunks, r.voxels.tiles().size()) << what << ": tiles were not split into chunks";
    EXPECT_EQ(r.header.brick_size(), 8);
    EXPECT_GE(r.progress, 1u) << what << ": no progress message";
  }
}

TEST_F(Service, GeneralizedInsideOnAnOpenMeshIsTheLocalResult) {
  // The bunny with a tenth of its faces gone (the first ones: a patch of the scan), so the
  // boundary is long and w comes from the tree, and a sphere with one face gone (w from the
  // boundary).
  Mesh bunny = test::load_cgal_mesh("bunny00");
  bunny.triangles.erase(
      bunny.triangles.begin(),
      bunny.triangles.begin() + std::ptrdiff_t(3 * (bunny.triangle_count() / 10)));
  Mesh sphere = test::make_sphere(1, {0, 0, 0});
  sphere.triangles.resize(sphere.triangles.size() - 3);
  for (const Mesh* mesh : {&bunny, &sphere}) {
    v1::VoxelizeRequest req = request_for(*mesh, 48, "center");
    req.mutable_options()->set_inside(v1::INSIDE_GENERALIZED);
    req.mutable_options()->set_tile_size(16);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    GridSpec spec;
    spec.resolution = 48;
    VoxelizeOptions o;
    o.target = Target::kCenter;
    o.inside = InsideRule::kGeneralized;
    o.threads = 1;
    o.tile_size = 16;
    const VoxelSet local = voxelize({*mesh}, make_grid(spec, referenced_bounds(*mesh)), o);
    EXPECT_GT(local.voxel_count(), 1000u);
    test::expect_same_result(local, r.voxels, "generalized");
  }
}

TEST_F(Service, AutoInsideIsTheLocalResultAndTheSummarySaysWhichRuleRan) {
  Mesh open = test::make_sphere(1, {0, 0, 0}, 32, 16);
  open.triangles.erase(open.triangles.begin(), open.triangles.begin() + 3 * 32);  // a cap
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 32, 16);
  const struct {
    const Mesh* mesh;
    v1::Inside used;
    uint64_t boundary_edges;
  } cases[] = {{&open, v1::INSIDE_GENERALIZED, 32}, {&closed, v1::INSIDE_WINDING, 0}};
  for (const auto& c : cases) {
    for (bool fill : {false, true}) {
      v1::VoxelizeRequest req = request_for(*c.mesh, 40, fill ? "crosshair" : "center");
      req.mutable_options()->set_fill(fill);
      req.mutable_options()->set_inside(v1::INSIDE_AUTO);
      req.mutable_options()->set_tile_size(16);
      const test::RemoteResult r = test::voxelize_remote(*stub_, req);
      ASSERT_TRUE(r.status.ok()) << r.status.error_message();
      GridSpec spec;
      spec.resolution = 40;
      VoxelizeOptions o;
      o.target = fill ? Target::kCrosshair : Target::kCenter;
      o.fill = fill;
      o.inside = InsideRule::kAuto;
      o.threads = 1;
      o.tile_size = 16;
      VoxelizeStats stats;
      const VoxelSet local =
          voxelize({*c.mesh}, make_grid(spec, referenced_bounds(*c.mesh)), o, &stats);
      test::expect_same_result(local, r.voxels, "auto");
      EXPECT_EQ(r.summary.inside_used(), c.used);
      EXPECT_EQ(r.summary.boundary_edges(), c.boundary_edges);
      EXPECT_EQ(wire::inside_to_proto(stats.inside_used), c.used);
    }
  }
  // Without a solid pass: the default rule, nothing measured.
  const test::RemoteResult r = test::voxelize_remote(*stub_, request_for(open, 16));
  ASSERT_TRUE(r.status.ok());
  EXPECT_EQ(r.summary.inside_used(), v1::INSIDE_WINDING);
  EXPECT_EQ(r.summary.boundary_edges(), 0u);
}

TEST_F(Service, SceneUploadedInPiecesIsVoxelizedByIdAndCachedOnce) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  const std::string bytes = wire::scene_to_proto({bunny}).SerializeAsString();
  std::string id, again;
  ASSERT_TRUE(test::upload_scene(*stub_, bytes, 1000, &id).ok());
  ASSERT_TRUE(test::upload_scene(*stub_, bytes, 77777, &again).ok());
  EXPECT_EQ(id, again) << "the id is not a function of the content";
  EXPECT_EQ(id, wire::content_hash(bytes));
  EXPECT_EQ(server_->stats().cached_scenes, 1u);
  for (const char* target : {"crosshair", "edges"}) {
    v1::VoxelizeRequest req;
    req.set_scene_id(id);
    req.mutable_grid()->set_resolution(150);
    req.set_target(target);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    EXPECT_EQ(r.header.scene_id(), id);
    test::expect_same_result(local_result(bunny, 150, *parse_target(target)), r.voxels, target);
  }
}

TEST_F(Service, RegionSplitJobReassemblesTheWholeResult) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  v1::VoxelizeRequest whole_req = request_for(bunny, 180, "diagonals");
  whole_req.mutable_options()->set_tile_size(32);
  const test::RemoteResult whole = test::voxelize_remote(*stub_, whole_req);
  ASSERT_TRUE(whole.status.ok()) << whole.status.error_message();
  const auto dims = whole.voxels.grid().dims;
  VoxelSet joined(whole.voxels.grid());
  uint64_t voxels = 0, tiles = 0;
  const int64_t cx = 61, cy = 95;  // not brick or tile aligned
  for (int part = 0; part < 4; ++part) {
    v1::VoxelizeRequest req = whole_req;
    v1::VoxelBox* b = req.mutable_grid()->mutable_region();
    b->set_lo_x(part & 1 ? cx : 0);
    b->set_hi_x(part & 1 ? dims[0] : cx);
    b->set_lo_y(part & 2 ? cy : 0);
    b->set_hi_y(part & 2 ? dims[1] : cy);
    b->set_lo_z(0);
    b->set_hi_z(dims[2]);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    voxels += r.voxels.voxel_count();
    tiles += r.summary.tiles();
    for (const TileBricks& t : r.voxels.tiles()) joined.append(TileBricks(t));
  }
  EXPECT_EQ(voxels, whole.voxels.voxel_count()) << "regions overlap or lose voxels";
  EXPECT_EQ(joined.sorted_bricks(), whole.voxels.sorted_bricks());
  EXPECT_LT(tiles, 4 * whole.summary.tiles()) << "every part computed every tile";
}

struct BadCase {
  std::string name;
  std::function<void(v1::VoxelizeRequest&)> spoil;
  grpc::StatusCode code;
  std::string field;  // the message must name it
};

TEST_F(Service, BadRequestsAreRefusedNamingTheFieldAndTheServerGoesOn) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const BadCase cases[] = {
      {"NaN vertex",
       [&](v1::VoxelizeRequest& r) { r.mutable_scene()->mutable_meshes(0)->set_positions(4, nan); },
       grpc::StatusCode::INVALID_ARGUMENT, "positions[4] (vertex 1, y) is not finite"},
      {"index out of range",
       [](v1::VoxelizeRequest& r) {
         r.mutable_scene()->mutable_meshes(0)->set_triangles(5, 99999);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "triangles[5] = 99999 is out of range"},
      {"ragged triangles",
       [](v1::VoxelizeRequest& r) { r.mutable_scene()->mutable_meshes(0)->add_triangles(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "not a multiple of 3"},
      {"bad transform",
       [](v1::VoxelizeRequest& r) {
         r.mutable_scene()->mutable_meshes(0)->mutable_transform()->add_m(1);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "scene.meshes[0].transform.m"},
      {"zero resolution", [](v1::VoxelizeRequest& r) { r.mutable_grid()->set_resolution(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution = 0"},
      {"negative resolution", [](v1::VoxelizeRequest& r) { r.mutable_grid()->set_resolution(-7); },
       grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution = -7"},
      {"huge resolution",
       [](v1::VoxelizeRequest& r) { r.mutable_grid()->set_resolution(int64_t{1} << 40); },
       grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution"},
      {"resolution over the server's grid limit",
       [](v1::VoxelizeRequest& r) { r.mutable_grid()->set_resolution(100000); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-grid-dim"},
      {"voxel count over 64 bits",
       [](v1::VoxelizeRequest& r) {
         v1::GridRequest* g = r.mutable_grid();
         g->set_voxel_size(1e-3);
         g->mutable_origin()->set_x(0);
         for (int a = 0; a < 3; ++a) g->add_dims(int64_t{1} << 30);  // 2^90 voxels
       },
       grpc::StatusCode::INVALID_ARGUMENT, "grid.dims.x"},
      {"tiny voxel size", [](v1::VoxelizeRequest& r) { r.mutable_grid()->set_voxel_size(1e-300); },
       grpc::StatusCode::INVALID_ARGUMENT, "grid"},
      {"no grid size", [](v1::VoxelizeRequest& r) { r.mutable_grid()->clear_resolution(); },
       grpc::StatusCode::INVALID_ARGUMENT, "grid: resolution or voxel_size"},
      {"unknown target", [](v1::VoxelizeRequest& r) { r.set_target("banana"); },
       grpc::StatusCode::INVALID_ARGUMENT, "target: unknown target 'banana'"},
      {"unknown engine",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_engine(v1::Engine(42)); },
       grpc::StatusCode::INVALID_ARGUMENT, "options.engine = 42"},
      {"bad tile size", [](v1::VoxelizeRequest& r) { r.mutable_options()->set_tile_size(12); },
       grpc::StatusCode::INVALID_ARGUMENT, "options.tile_size = 12"},
      {"empty scene", [](v1::VoxelizeRequest& r) { r.mutable_scene()->clear_meshes(); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene: has no geometry"},
      {"mesh without primitives",
       [](v1::VoxelizeRequest& r) { r.mutable_scene()->mutable_meshes(0)->clear_triangles(); },
       grpc::StatusCode::INVALID_ARGUMENT, "has no triangles or quads"},
      {"no scene", [](v1::VoxelizeRequest& r) { r.clear_scene(); },
       grpc::StatusCode::INVALID_ARGUMENT, "scene: give scene or scene_id"},
      {"unknown scene id", [](v1::VoxelizeRequest& r) { r.set_scene_id("sha256:0123"); },
       grpc::StatusCode::NOT_FOUND, "scene_id: 'sha256:0123'"},
      {"region outside the grid",
       [](v1::VoxelizeRequest& r) {
         v1::VoxelBox* b = r.mutable_grid()->mutable_region();
         b->set_hi_x(1000);
         b->set_hi_y(4);
         b->set_hi_z(4);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "grid.region: lo_x = 0, hi_x = 1000"},
      {"memory budget over the server's",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_memory_budget_mib(1 << 30); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "options.memory_budget_mib"},
      {"result over max_bricks",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_max_bricks(3); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "max_bricks"},
      {"solid vote without a solid",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_solid_vote(true); },
       grpc::StatusCode::INVALID_ARGUMENT, "options.solid_vote"},
      {"inside rule without a solid",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_inside(v1::INSIDE_GENERALIZED); },
       grpc::StatusCode::INVALID_ARGUMENT, "options.inside"},
      {"unknown inside rule",
       [](v1::VoxelizeRequest& r) {
         r.mutable_options()->set_fill(true);
         r.mutable_options()->set_inside(v1::Inside(7));
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.inside = 7"},
      {"solid vote with the generalized rule",
       [](v1::VoxelizeRequest& r) {
         r.mutable_options()->set_fill(true);
         r.mutable_options()->set_solid_vote(true);
         r.mutable_options()->set_inside(v1::INSIDE_GENERALIZED);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.solid_vote"},
      {"solid vote with the auto rule",
       [](v1::VoxelizeRequest& r) {
         r.mutable_options()->set_fill(true);
         r.mutable_options()->set_solid_vote(true);
         r.mutable_options()->set_inside(v1::INSIDE_AUTO);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "conflicts with inside = auto"},
      {"auto rule without a solid",
       [](v1::VoxelizeRequest& r) { r.mutable_options()->set_inside(v1::INSIDE_AUTO); },
       grpc::StatusCode::INVALID_ARGUMENT, "options.inside = auto"},
  };
  const Mesh sphere = test::make_sphere(1, {0, 0, 0});
  for (const BadCase& c : cases) {
    v1::VoxelizeRequest req = request_for(sphere, 32);
    c.spoil(req);
    const test::RemoteResult r = test::voxelize_remote(*stub_, req);
    EXPECT_EQ(r.status.error_code(), c.code) << c.name << ": " << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.field), std::string::npos)
        << c.name << ": '" << r.status.error_message() << "' does not name " << c.field;
    EXPECT_EQ(r.chunks, 0u) << c.name;
    expect_still_serving();
  }
}

TEST_F(Service, MalformedUploadBytesAndOversizedScenesAreRefused) {
  std::string id;
  const std::string garbage = "\xff\xff\xff\xff\x0f this is not a protobuf";
  grpc::Status s = test::upload_scene(*stub_, garbage, 7, &id);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
  EXPECT_NE(s.error_message().find("scene_part"), std::string::npos) << s.error_message();
  // Well-formed bytes of a bad scene are refused by the same gate as inline scenes.
  Mesh m = test::make_box({0, 0, 0}, {1, 1, 1});
  m.triangles[2] = 100;
  s = test::upload_scene(*stub_, wire::scene_to_proto({m}).SerializeAsString(), 50, &id);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("scene.meshes[0]"), std::string::npos) << s.error_message();
  EXPECT_EQ(server_->stats().cached_scenes, 0u);
  expect_still_serving();

  ServerConfig c = test::server_config();
  c.max_message_bytes = 64 << 10;
  c.max_scene_bytes = 200 << 10;
  c.max_triangles = 5000;
  start(c);
  const Mesh bunny = test::load_cgal_mesh("bunny00");  // 75k triangles, ~1 MB
  const test::RemoteResult big = test::voxelize_remote(*stub_, request_for(bunny, 32));
  EXPECT_EQ(big.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << big.status.error_message();
  s = test::upload_scene(*stub_, wire::scene_to_proto({bunny}).SerializeAsString(), 32 << 10, &id);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_NE(s.error_message().find("--max-scene-mib"), std::string::npos) << s.error_message();
  // Uploads in progress together are bounded by the cache size.
  c.max_triangles = 1 << 20;
  c.cache_bytes = 150 << 10;
  start(c);
  {
    grpc::ClientContext first_ctx;
    v1::UploadSceneResponse first_resp;
    auto first = stub_->UploadScene(&first_ctx, &first_resp);
    v1::UploadSceneRequest part;
    part.set_scene_part(std::string(50 << 10, '\0'));  // under --max-message-mib (64 KiB here)
    ASSERT_TRUE(first->Write(part));
    ASSERT_TRUE(first->Write(part));  // 100 KiB held by an upload that has not finished
    // Until the server has received both parts (its own count; the writes only queued them).
    const auto until = Clock::now() + std::chrono::seconds(60);
    while (server_->stats().upload_bytes < (100 << 10) && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_EQ(server_->stats().upload_bytes, uint64_t(100 << 10));
    s = test::upload_scene(*stub_, std::string(60 << 10, '\0'), 30 << 10, &id);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    EXPECT_NE(s.error_message().find("--cache-mib"), std::string::npos) << s.error_message();
    first_ctx.TryCancel();
    first->Finish();
  }
  c.max_triangles = 5000;
  c.cache_bytes = 64 << 20;
  start(c);
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 96, 48);  // 9k triangles, ~100 KB
  s = test::upload_scene(*stub_, wire::scene_to_proto({sphere}).SerializeAsString(), 32 << 10, &id);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_NE(s.error_message().find("--max-triangles"), std::string::npos) << s.error_message();
  expect_still_serving();
}

TEST_F(Service, ListTargetsGivesTheCatalogue) {
  grpc::ClientContext ctx;
  v1::ListTargetsResponse resp;
  ASSERT_TRUE(stub_->ListTargets(&ctx, {}, &resp).ok());
  ASSERT_EQ(size_t(resp.targets_size()), target_catalogue().size());
  EXPECT_EQ(resp.targets(0).name(), "crosshair");
  EXPECT_EQ(resp.targets(0).separation(), 6);
}

TEST_F(Service, CancellationMidStreamStopsTheEngineWithinASecond) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  grpc::ClientContext ctx;
  auto reader = stub_->Voxelize(&ctx, long_request(bunny));
  v1::VoxelizeResponse msg;
  int chunks = 0;
  while (chunks < 2 && reader->Read(&msg)) chunks += msg.has_chunk();
  ASSERT_EQ(chunks, 2) << "no chunks arrived";
  const auto cancelled = Clock::now();
  ctx.TryCancel();
  while (reader->Read(&msg)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  const service::JobRecord job = wait_for_job_end(*server_);
  EXPECT_EQ(job.status, "CANCELLED");
  EXPECT_LT(std::chrono::duration<double>(job.engine_stopped - cancelled).count(), 1.0)
      << "the engine went on after the cancel";
  EXPECT_EQ(server_->stats().running_jobs, 0);
  expect_still_serving();
}

TEST_F(Service, ExpiredDeadlineStopsTheEngineWithinASecond) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  // The deadline must pass while the engine streams, which on a loaded machine may take a while
  // to begin: the deadline doubles until the server's record shows chunks sent before it.
  service::JobRecord job;
  Clock::time_point deadline;
  for (double seconds = 0.4; seconds < 60; seconds *= 2) {
    deadline = Clock::now() +
               std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    const test::RemoteResult r = test::voxelize_remote(*stub_, long_request(bunny), seconds);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    job = wait_for_job_end(*server_, 60);
    if (job.chunks > 0) break;
  }
  EXPECT_TRUE(job.status == "DEADLINE_EXCEEDED" || job.status == "CANCELLED") << job.status;
  ASSERT_GT(job.chunks, 0u) << "the job had not started streaming: the test proves nothing";
  EXPECT_LT(std::chrono::duration<double>(job.engine_stopped - deadline).count(), 1.0);

  // The server's own maximum job time applies when the client sets no deadline.
  ServerConfig c = test::server_config();
  c.max_job_seconds = 0.3;
  start(c);
  const auto begun = Clock::now();
  const test::RemoteResult r2 = test::voxelize_remote(*stub_, long_request(bunny), 100);
  EXPECT_EQ(r2.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << r2.status.error_message();
  const service::JobRecord job2 = wait_for_job_end(*server_);
  EXPECT_LT(std::chrono::duration<double>(job2.engine_stopped - begun).count(), 1.3);
}

TEST_F(Service, SlowReaderPausesTheEngineWithBoundedServerMemory) {
  ServerConfig c = test::server_config();
  c.default_chunk_bytes = 32 << 10;
  start(c);
  // A solid box filling a 640^3 grid: 512 k bricks, ~39 MB of chunks, far more than what
  // HTTP/2 flow control and the sockets hold (~5 MB on loopback).
  const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  v1::VoxelizeRequest req = request_for(box, 638, "center");
  req.mutable_options()->set_tile_size(64);
  grpc::ClientContext ctx;
  auto reader = stub_->Voxelize(&ctx, req);
  v1::VoxelizeResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  ASSERT_TRUE(msg.has_header());
  // Read nothing for a while: the engine must stall with the client's window full.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const service::ServiceStats paused = server_->stats();
  ASSERT_FALSE(paused.recent.empty());
  const service::JobRecord& job = paused.recent.back();
  EXPECT_TRUE(job.running) << "the job ran to the end although nobody read it";
  const uint64_t total = 80ull * 80 * 80 * 76;
  EXPECT_LT(job.bytes_written, total / 3) << "the server ran far ahead of the reader";
  // Server-side memory of the stream: one chunk in flight plus the tile being encoded
  // (512 bricks of a 64^3 tile).
  const uint64_t bound = uint64_t(32 << 10) + 512 * sizeof(Brick) + 4096;
  EXPECT_LE(job.peak_buffered_bytes, bound);
  // Now read everything: the result is complete.
  while (reader->Read(&msg)) {
  }
  ASSERT_TRUE(reader->Finish().ok());
  const service::JobRecord done = wait_for_job_end(*server_);
  EXPECT_EQ(done.status, "OK");
  EXPECT_EQ(done.bytes_written, total);
  EXPECT_LE(done.peak_buffered_bytes, bound);
  EXPECT_GT(done.peak_buffered_bytes, uint64_t(16 << 10)) << "the accounting counts nothing";
}

TEST_F(Service, ThirtyTwoConcurrentClientsAllGetCorrectResults) {
  ServerConfig c = test::server_config();
  c.max_jobs = 4;
  c.max_queued = 32;
  c.engine_threads = 1;
  c.queue_wait_seconds = 30;
  start(c);
  const Mesh torus = test::make_torus(2, 0.7, {0, 0, 0}, 48, 24);
  const char* targets[] = {"crosshair", "diagonals", "edges", "tunnel-free-18"};
  std::vector<VoxelSet> expected;
  for (const char* t : targets) expected.push_back(local_result(torus, 48, *parse_target(t)));
  std::vector<test::RemoteResult> results(32);
  std::vector<std::thread> clients;
  for (size_t i = 0; i < results.size(); ++i)
    clients.emplace_back([&, i] {
      // Connected first: 32 simultaneous first connections on a loaded machine can fail one
      // attempt transiently, which is the channel's business, not the server's.
      auto stub = test::voxelizer_stub(server_->port(), /*connect=*/true);
      results[i] = test::voxelize_remote(*stub, request_for(torus, 48, targets[i % 4]));
    });
  for (std::thread& t : clients) t.join();
  for (size_t i = 0; i < results.size(); ++i) {
    ASSERT_TRUE(results[i].status.ok()) << i << ": " << results[i].status.error_message();
    test::expect_same_result(expected[i % 4], results[i].voxels, "client " + std::to_string(i));
  }
  EXPECT_EQ(server_->stats().started_jobs, 32u);
}

TEST_F(Service, JobsOverTheLimitAreRefusedQuicklyWithResourceExhausted) {
  ServerConfig c = test::server_config();
  c.max_jobs = 2;
  c.max_queued = 1;
  c.queue_wait_seconds = 0.2;
  start(c);
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  // Each admitted job takes a second or more, so all 32 arrive while the first ones run. The
  // scene goes by id: the requests are small, so a refusal costs no parsing of a 1 MB message.
  std::string id;
  ASSERT_TRUE(
      test::upload_scene(*stub_, wire::scene_to_proto({bunny}).SerializeAsString(), 1 << 20, &id)
          .ok());
  v1::VoxelizeRequest req;
  req.set_scene_id(id);
  req.mutable_grid()->set_resolution(512);
  req.set_target("foam");
  struct Outcome {
    grpc::StatusCode code;
    double seconds;
  };
  std::vector<Outcome> outcomes(32);
  std::vector<std::thread> clients;
  std::atomic<int> ready{0};
  for (size_t i = 0; i < outcomes.size(); ++i)
    clients.emplace_back([&, i] {
      auto stub = test::voxelizer_stub(server_->port(), /*connect=*/true);
      ++ready;
      while (ready.load() < 32) std::this_thread::yield();
      const auto t0 = Clock::now();
      const test::RemoteResult r = test::voxelize_remote(*stub, req, 60);
      outcomes[i] = {r.status.error_code(),
                     std::chrono::duration<double>(Clock::now() - t0).count()};
    });
  for (std::thread& t : clients) t.join();
  int ok = 0, refused = 0;
  for (const Outcome& o : outcomes) {
    if (o.code == grpc::StatusCode::OK) ++ok;
    if (o.code == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++refused;
      EXPECT_LT(o.seconds, 0.5 + 0.5) << "a refusal took too long";
    }
  }
  EXPECT_EQ(ok + refused, 32);
  EXPECT_GE(ok, 2);
  EXPECT_GE(refused, 20);
  EXPECT_EQ(server_->stats().refused_jobs, uint64_t(refused));
}

}  // namespace
}  // namespace topovox
