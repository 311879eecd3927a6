// Hostile clients against a real server on 127.0.0.1: streams nobody reads, uploads that stall,
// requests that grow when parsed or expanded, malformed bytes, huge or control-character
// strings, a drain while a stream is blocked. After each attack a small request still succeeds.
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/service_client.h"
#include "support/test_meshes.h"
#include "topovox/raster2d.h"
#include "topovox/service/server.h"
#include "topovox/wire/raster.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

using Clock = std::chrono::steady_clock;
using service::ServerConfig;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// A solid box filling a 640^3 grid: 512 k bricks, ~39 MB of chunks, far more than HTTP/2 flow
// control and the sockets hold, so a client that reads nothing stalls the job.
v1::VoxelizeRequest big_stream_request() {
  v1::VoxelizeRequest r;
  *r.mutable_scene() = wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 1, 1})});
  r.mutable_grid()->set_resolution(638);
  r.set_target("center");
  r.mutable_options()->set_tile_size(64);
  return r;
}

// `copies` placements of `prototype`: empty transforms (identity, 2 bytes each on the wire) or
// translations (12 doubles each).
v1::Scene instanced_scene(const Mesh& prototype, int copies, bool translated) {
  v1::Scene s = wire::scene_to_proto({prototype});
  v1::Instances* in = s.add_instances();
  in->set_mesh(0);
  for (int i = 0; i < copies; ++i) {
    v1::Transform* t = in->add_transforms();
    if (translated)
      for (int k = 0; k < 12; ++k) t->add_m(k % 5 == 0 ? 1.0 : k == 3 ? 0.001 * i : 0.0);
  }
  return s;
}

// One call of `method` with `bytes` as its only request message, through gRPC's generic stub
// (no typed serialization on the client): the status the server answers.
grpc::Status raw_call(int port, const std::string& method, const std::string& bytes) {
  auto channel = client::open_channel("127.0.0.1:" + std::to_string(port));
  grpc::GenericStub stub(channel);
  grpc::ClientContext ctx;
  client::set_deadline(ctx, 60);
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(&ctx, method, &cq);
  void* tag = nullptr;
  bool ok = false;
  auto step = [&](intptr_t t) {
    EXPECT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(tag, reinterpret_cast<void*>(t));
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  step(1);
  grpc::Slice slice(bytes);
  grpc::ByteBuffer message(&slice, 1);
  call->Write(message, reinterpret_cast<void*>(2));
  step(2);
  call->WritesDone(reinterpret_cast<void*>(3));
  step(3);
  grpc::ByteBuffer response;
  do {
    call->Read(&response, reinterpret_cast<void*>(4));
  } while (step(4));
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  step(5);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

class HostileClients : public ::testing::Test {
 protected:
  void start(const ServerConfig& config) {
    server_ = std::make_unique<service::Server>(config);
    stub_ = test::voxelizer_stub(server_->port());
  }
  void SetUp() override { start(test::server_config()); }
  // A small request succeeds (the attack left the server serving, its slots free).
  void expect_still_serving() {
    v1::VoxelizeRequest r;
    *r.mutable_scene() = wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 2, 3})});
    r.mutable_grid()->set_resolution(16);
    auto stub = test::voxelizer_stub(server_->port());
    const test::RemoteResult rr = test::voxelize_remote(*stub, r, 60);
    ASSERT_TRUE(rr.status.ok()) << rr.status.error_message();
    EXPECT_GT(rr.voxels.voxel_count(), 0u);
  }
  std::unique_ptr<service::Server> server_;
  std::unique_ptr<v1::Voxelizer::Stub> stub_;
};

TEST_F(HostileClients, AStreamNobodyReadsIsEndedAfterTheStallLimitAndFreesItsSlot) {
  ServerConfig c = test::server_config();
  c.max_jobs = 1;
  c.max_stall_seconds = 1;
  start(c);
  grpc::ClientContext ctx;
  auto reader = stub_->Voxelize(&ctx, big_stream_request());
  v1::VoxelizeResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  ASSERT_TRUE(msg.has_header());
  // Nothing more is read. The job's one slot must come free long before --max-job-seconds.
  const service::JobRecord job = test::wait_for_job_end(*server_);
  EXPECT_EQ(job.status, "RESOURCE_EXHAUSTED");
  EXPECT_GT(job.chunks, 0u);
  EXPECT_LT(job.bytes_written, 39000000u) << "the job ran to its end: nothing stalled";
  EXPECT_EQ(server_->stats().running_jobs, 0);
  expect_still_serving();
  ctx.TryCancel();
}

TEST_F(HostileClients, ARasterResultNobodyReadsIsFreedAfterTheStallLimit) {
  ServerConfig c = test::server_config();
  c.max_jobs = 1;
  c.max_stall_seconds = 1;
  start(c);
  // A filled 2048 x 2048 square: 4.2 M pixels with their path index, ~60 MB of chunks.
  raster2d::RasterInput in;
  in.width = in.height = 2048;
  raster2d::Path p;
  raster2d::move_to(p, {0.5, 0.5});
  for (raster2d::Point q : {raster2d::Point{2047.5, 0.5}, raster2d::Point{2047.5, 2047.5},
                            raster2d::Point{0.5, 2047.5}})
    raster2d::line_to(p, q);
  raster2d::close_contour(p);
  p.fill = true;
  p.stroke = false;
  in.paths.push_back(p);
  v1::RasterizeRequest req = wire::raster_to_proto(in);
  req.set_target("center");
  req.mutable_options()->set_path_index(true);
  grpc::ClientContext ctx;
  auto reader = stub_->Rasterize(&ctx, req);
  v1::RasterizeResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  ASSERT_TRUE(msg.has_header());
  const service::JobRecord job = test::wait_for_job_end(*server_);
  EXPECT_EQ(job.status, "RESOURCE_EXHAUSTED");
  // While it waited, the job record counted the result it held (2047^2 pixels of 12 bytes).
  EXPECT_GE(job.peak_buffered_bytes, 2047ull * 2047 * 12);
  expect_still_serving();
  ctx.TryCancel();
}

TEST_F(HostileClients, AnUploadThatSendsNothingIsEndedAndItsBytesReleased) {
  ServerConfig c = test::server_config();
  c.max_stall_seconds = 1;
  c.max_message_bytes = 64 << 10;
  c.cache_bytes = 150 << 10;  // also the bound of all uploads in progress together
  start(c);
  grpc::ClientContext stalled_ctx;
  v1::UploadSceneResponse stalled_resp;
  auto stalled = stub_->UploadScene(&stalled_ctx, &stalled_resp);
  v1::UploadSceneRequest part;
  part.set_scene_part(std::string(50 << 10, '\0'));
  ASSERT_TRUE(stalled->Write(part));
  ASSERT_TRUE(stalled->Write(part));  // 100 KiB held, then nothing more is sent
  // The server ends the upload, which the client sees as the end of its call.
  const grpc::Status ended = stalled->Finish();
  EXPECT_FALSE(ended.ok());
  // Its 100 KiB are released: another 100 KiB upload fits under the 150 KiB bound.
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 64, 48);
  const std::string bytes = wire::scene_to_proto({sphere}).SerializeAsString();
  ASSERT_GT(bytes.size(), size_t(60 << 10));
  std::string id;
  const grpc::Status s = test::upload_scene(*stub_, bytes, 30 << 10, &id);
  EXPECT_TRUE(s.ok()) << s.error_message();
  expect_still_serving();
}

TEST_F(HostileClients, ParsingAnUploadWaitsForAJobSlot) {
  ServerConfig c = test::server_config();
  c.max_jobs = 1;
  c.queue_wait_seconds = 0.2;
  start(c);
  // The one slot is held by a job nobody reads (it stalls with the slot held).
  grpc::ClientContext ctx;
  auto reader = stub_->Voxelize(&ctx, big_stream_request());
  test::wait_for_streaming(*server_);
  // An upload's parse and gate are work like a job's: without a slot the upload is refused.
  std::string id;
  const std::string bytes =
      wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 1, 1})}).SerializeAsString();
  const grpc::Status s = test::upload_scene(*stub_, bytes, 1 << 20, &id);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_NE(s.error_message().find("max_jobs"), std::string::npos) << s.error_message();
  ctx.TryCancel();
  test::wait_for_job_end(*server_);
  EXPECT_TRUE(test::upload_scene(*stub_, bytes, 1 << 20, &id).ok());
  expect_still_serving();
}

TEST_F(HostileClients, RequestsThatGrowWhenParsedAreRefusedBeforeParsing) {
  ServerConfig c = test::server_config();
  c.memory_budget = uint64_t(16) << 20;
  start(c);
  // Half a million empty transforms: 1 MB on the wire, some 35 MB as parsed messages.
  const v1::Scene scene = instanced_scene(test::make_box({0, 0, 0}, {1, 1, 1}), 1 << 19, false);
  const std::string bytes = scene.SerializeAsString();
  ASSERT_LT(bytes.size(), size_t(3) << 19);
  std::string id;
  const grpc::Status up = test::upload_scene(*stub_, bytes, 1 << 20, &id);
  EXPECT_EQ(up.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << up.error_message();
  EXPECT_NE(up.error_message().find("--memory-budget-mib"), std::string::npos)
      << up.error_message();
  EXPECT_EQ(server_->stats().cached_scenes, 0u);
  v1::VoxelizeRequest inline_req;
  *inline_req.mutable_scene() = scene;
  inline_req.mutable_grid()->set_resolution(32);
  const test::RemoteResult r = test::voxelize_remote(*stub_, inline_req, 60);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << r.status.error_message();
  EXPECT_NE(r.status.error_message().find("VoxelizeRequest: parsing it takes"), std::string::npos)
      << r.status.error_message();
  EXPECT_EQ(r.chunks, 0u);
  expect_still_serving();
}

TEST_F(HostileClients, InstancedCopiesAreCountedAgainstTheBudgetAndLimitsBeforeExpanding) {
  ServerConfig c = test::server_config();
  c.memory_budget = uint64_t(64) << 20;
  // A 20,000-vertex prototype placed 2,000 times: 40 M vertices, about 1.4 GB once placed in
  // lattice space, from a 300 KB request. Refused from the counts, at once.
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 200, 100);
  ASSERT_GT(sphere.vertex_count(), 19000u);
  v1::VoxelizeRequest req;
  *req.mutable_scene() = instanced_scene(sphere, 2000, true);
  req.mutable_grid()->set_resolution(64);
  c.max_triangles = uint64_t(1) << 30;
  start(c);
  test::RemoteResult r = test::voxelize_remote(*stub_, req, 60);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << r.status.error_message();
  EXPECT_NE(r.status.error_message().find("scene.instances: placing the instanced copies"),
            std::string::npos)
      << r.status.error_message();
  EXPECT_NE(r.status.error_message().find("--memory-budget-mib"), std::string::npos);
  EXPECT_EQ(r.chunks, 0u);
  // The same copies over --max-triangles are refused by count, naming it.
  c.max_triangles = 1 << 22;
  start(c);
  r = test::voxelize_remote(*stub_, req, 60);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(r.status.error_message().find("instanced copies included"), std::string::npos)
      << r.status.error_message();
  EXPECT_NE(r.status.error_message().find("--max-triangles"), std::string::npos);
  expect_still_serving();
}

TEST_F(HostileClients, TheSceneCacheCountsWhatInstancedScenesHold) {
  ServerConfig c = test::server_config();
  c.cache_bytes = 4 << 20;
  start(c);
  // Each scene: one box placed 20,000 times (~2.1 MB of transforms held by the server).
  constexpr int kCopies = 20000;
  for (int s = 0; s < 6; ++s) {
    const std::string bytes =
        instanced_scene(test::make_box({0, 0, 0}, {1, 1, 1.0 + s}), kCopies, true)
            .SerializeAsString();
    std::string id;
    const grpc::Status up = test::upload_scene(*stub_, bytes, 1 << 20, &id);
    ASSERT_TRUE(up.ok()) << up.error_message();
  }
  const service::ServiceStats st = server_->stats();
  EXPECT_LE(st.cached_bytes, c.cache_bytes);
  EXPECT_LE(st.cached_scenes, 2u) << "six scenes of 2 MB each all cached in 4 MiB";
  EXPECT_GE(st.cached_bytes, st.cached_scenes * kCopies * sizeof(Instance))
      << "the cache does not count the instances' transforms";
  expect_still_serving();
}

TEST_F(HostileClients, MalformedRequestBytesAreInvalidArgumentNamingTheMessage) {
  const std::string garbage = "\xff\xff\xff\xff\x0f not a protobuf \x0b";
  const struct {
    const char* method;
    const char* message;
  } calls[] = {
      {"/topovox.v1.Voxelizer/Voxelize", "topovox.v1.VoxelizeRequest"},
      {"/topovox.v1.Voxelizer/Rasterize", "topovox.v1.RasterizeRequest"},
      {"/topovox.v1.Voxelizer/UploadScene", "topovox.v1.UploadSceneRequest"},
      {"/topovox.v1.Voxelizer/ListTargets", "topovox.v1.ListTargetsRequest"},
  };
  for (const auto& c : calls) {
    const grpc::Status s = raw_call(server_->port(), c.method, garbage);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.method << ": " << s.error_message();
    EXPECT_NE(s.error_message().find(std::string("is not a valid ") + c.message), std::string::npos)
        << c.method << ": " << s.error_message();
    expect_still_serving();
  }
  // A string field that is not UTF-8, and a nesting deeper than any real request.
  v1::VoxelizeRequest with_id;
  with_id.set_request_id("x");
  std::string bad_utf8 = with_id.SerializeAsString();
  bad_utf8.back() = '\xc3';
  EXPECT_EQ(raw_call(server_->port(), calls[0].method, bad_utf8).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  std::string deep;
  for (int i = 0; i < 200; ++i) deep = "\x0a" + std::string(1, char(deep.size())) + deep;
  EXPECT_EQ(raw_call(server_->port(), calls[0].method, deep.substr(0, 120)).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  expect_still_serving();
}

TEST_F(HostileClients, HugeClientStringsAreCutInErrorMessages) {
  const std::string huge(1 << 20, 'a');
  v1::VoxelizeRequest req;
  *req.mutable_scene() = wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 1, 1})});
  req.mutable_grid()->set_resolution(16);
  req.set_target(huge);
  test::RemoteResult r = test::voxelize_remote(*stub_, req, 60);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << r.status.error_message().substr(0, 200);
  EXPECT_NE(r.status.error_message().find("target: unknown target 'aaaa"), std::string::npos);
  EXPECT_NE(r.status.error_message().find("...(1048576 bytes)"), std::string::npos);
  EXPECT_LT(r.status.error_message().size(), 2000u);
  v1::VoxelizeRequest by_id;
  by_id.set_scene_id(huge + "\n\x1b[31m");
  by_id.mutable_grid()->set_resolution(16);
  r = test::voxelize_remote(*stub_, by_id, 60);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LT(r.status.error_message().size(), 2000u);
  v1::RasterizeRequest raster;
  raster.set_width(8);
  raster.set_height(8);
  raster.set_target(huge);
  raster.add_paths()->CopyFrom(wire::raster_to_proto([] {
                                 raster2d::RasterInput in;
                                 in.width = in.height = 8;
                                 raster2d::Path p;
                                 raster2d::move_to(p, {1, 1});
                                 raster2d::line_to(p, {6, 5});
                                 in.paths.push_back(p);
                                 return in;
                               }())
                                   .paths(0));
  grpc::ClientContext ctx;
  wire::RasterizeStreamReader stream(raster);
  const grpc::Status rs = client::read_rasterize(*stub_, ctx, raster, stream);
  EXPECT_EQ(rs.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_LT(rs.error_message().size(), 2000u);
  expect_still_serving();
}

TEST_F(HostileClients, DrainStopsAStreamBlockedOnItsClientWithinASecondOfTheGrace) {
  ServerConfig c = test::server_config();
  c.drain_seconds = 0.5;
  start(c);
  grpc::ClientContext ctx;
  auto reader = stub_->Voxelize(&ctx, big_stream_request());
  v1::VoxelizeResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  test::wait_for_streaming(*server_);  // then blocked: nobody reads
  const auto drain_started = Clock::now();
  EXPECT_FALSE(server_->drain()) << "a job nobody reads cannot have finished";
  const service::JobRecord job = test::wait_for_job_end(*server_);
  EXPECT_LT(seconds_between(drain_started, job.engine_stopped), c.drain_seconds + 1.0)
      << "the job went on after the grace period";
  ctx.TryCancel();
}

// The request log with client strings full of newlines and escape sequences: one line per
// request, whatever they contain.
TEST(RequestLog, ClientStringsCannotForgeOrFloodLogLines) {
  test::ScratchDir dir("log");
  test::ServerProcess server(TOPOVOX_SERVER_BIN, {"--threads", "1"}, dir.file("log"));
  ASSERT_GT(server.port(), 0);
  auto stub = test::voxelizer_stub(server.port());
  v1::VoxelizeRequest req;
  req.set_scene_id("sha256:x\ntopovox-server: rpc=Voxelize id=999 forged status=OK");
  req.set_request_id("r\r\n\x1b[2Jtopovox-server: rpc=UploadScene id=998 forged" +
                     std::string(100000, 'z'));
  req.mutable_grid()->set_resolution(8);
  EXPECT_EQ(test::voxelize_remote(*stub, req, 60).status.error_code(), grpc::StatusCode::NOT_FOUND);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait_exit(60), 0);
  const std::string log = test::read_text(dir.file("log"));
  EXPECT_EQ(log.find("\ntopovox-server: rpc=Voxelize id=999"), std::string::npos) << log;
  EXPECT_EQ(log.find("\ntopovox-server: rpc=UploadScene id=998"), std::string::npos);
  EXPECT_EQ(log.find('\x1b'), std::string::npos);
  EXPECT_EQ(log.find('\r'), std::string::npos);
  EXPECT_NE(log.find("id=999 forged"), std::string::npos) << "the scene id is not logged";
  EXPECT_LT(log.size(), 10000u) << "a 100 KB request id was logged whole";
}

// Until raster2d takes a memory budget (RasterOptions::memory_budget, branch raster12), the
// server can only pass its budget on; with it, a 70-byte request asking for a 16384^2 fill with
// path indices (gigabytes) is refused by the estimate before anything is allocated.
template <class Options>
constexpr bool kHasMemoryBudget = requires(Options o) {
  o.memory_budget = uint64_t{1};
};
constexpr bool kRasterHasMemoryBudget = kHasMemoryBudget<raster2d::RasterOptions>;

TEST_F(HostileClients, ARasterJobOverTheMemoryBudgetIsRefusedBeforeAllocating) {
  if (!kRasterHasMemoryBudget) GTEST_SKIP() << "raster2d has no RasterOptions::memory_budget yet";
  ServerConfig c = test::server_config();
  c.memory_budget = uint64_t(256) << 20;
  start(c);
  raster2d::RasterInput in;
  in.width = in.height = 16384;
  raster2d::Path p;
  raster2d::move_to(p, {0, 0});
  raster2d::line_to(p, {16384, 0});
  raster2d::line_to(p, {16384, 16384});
  raster2d::line_to(p, {0, 16384});
  raster2d::close_contour(p);
  p.fill = true;
  p.stroke = false;
  in.paths.push_back(p);
  v1::RasterizeRequest req = wire::raster_to_proto(in);
  req.set_target("center");
  req.mutable_options()->set_path_index(true);
  ASSERT_LT(req.ByteSizeLong(), 200u);
  grpc::ClientContext ctx;
  client::set_deadline(ctx, 60);
  wire::RasterizeStreamReader stream(req);
  const auto t0 = Clock::now();
  const grpc::Status s = client::read_rasterize(*stub_, ctx, req, stream);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_EQ(stream.chunks(), 0u);
  EXPECT_LT(seconds_between(t0, Clock::now()), 5.0) << "refused after the work, not before";
  expect_still_serving();
}

}  // namespace
}  // namespace topovox
