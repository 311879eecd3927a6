// The topovox-server executable with real clients: the remote CLI writes the same files as a
// local run, the Python client decodes the same voxels, health, status messages, SIGTERM drain.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "server/geometry_scene.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/service_client.h"
#include "support/test_meshes.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

using test::read_text;

using topovox::test::CmdRun;
using topovox::test::shell;

CmdRun cli(const std::string& args) {
  return shell(std::string(TOPOVOX_CLI) + " " + args);
}

class Process : public ::testing::Test {
 protected:
  void start(const std::vector<std::string>& flags = {}) {
    std::vector<std::string> all = {"--threads", "2"};
    all.insert(all.end(), flags.begin(), flags.end());
    server_ = std::make_unique<test::ServerProcess>(TOPOVOX_SERVER_BIN, all, dir_.file("log"));
    ASSERT_GT(server_->port(), 0) << read_text(dir_.file("log"));
  }
  std::string path(const std::string& name) const { return dir_.file(name); }
  test::ScratchDir dir_{"server"};
  std::unique_ptr<test::ServerProcess> server_;
};

TEST_F(Process, RemoteCliWritesByteIdenticalFilesToTheLocalRun) {
  start();
  struct Case {
    std::string mesh, flags;
  };
  const Case cases[] = {
      {"bunny00.off", "--resolution 96"},
      {"bunny00.off", "--resolution 64 --target tunnel-free-18 --upload"},
      {"fandisk.off", "--resolution 80 --target center --tile 32"},
      {"elephant.off", "--resolution 90 --padding 3 --target crosshair --fill"},
      {"fandisk.off", "--voxel-size 0.006 --target cover"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string mesh = test::testdata_path(c.mesh), tag = std::to_string(n++);
    std::string local_outs, remote_outs;
    for (const char* ext : {".ply", ".ijk", ".binvox", ".vox", ".vdb"}) {
      local_outs += " -o " + path("local" + tag + ext);
      remote_outs += " -o " + path("remote" + tag + ext);
    }
    const CmdRun local = cli("voxelize " + mesh + " " + c.flags + local_outs);
    ASSERT_EQ(local.code, 0) << local.output;
    const CmdRun remote =
        cli("voxelize " + mesh + " " + c.flags + remote_outs + " --server " + server_->address());
    ASSERT_EQ(remote.code, 0) << remote.output;
    EXPECT_NE(remote.output.find("on " + server_->address()), std::string::npos) << remote.output;
    for (const char* ext : {".ply", ".ijk", ".binvox", ".vox", ".vdb"}) {
      std::string a = read_text(path("local" + tag + ext)),
                  b = read_text(path("remote" + tag + ext));
      // OpenVDB writes a random UUID (36 characters at byte 21) into every file's header, so two
      // local runs differ there too; every other byte must match.
      if (std::string(ext) == ".vdb" && a.size() > 57 && b.size() > 57)
        for (size_t i = 21; i < 57; ++i) a[i] = b[i] = '-';
      EXPECT_FALSE(a.empty()) << c.mesh << ext;
      EXPECT_TRUE(a == b) << c.mesh << " " << c.flags << ": " << ext << " differs";
    }
  }
  // The scene uploaded above is cached: the same request by id needs no upload.
  const CmdRun again = cli("voxelize " + test::testdata_path("bunny00.off") +
                           " --resolution 64 --target tunnel-free-18 --upload -o " +
                           path("again.ijk") + " --server " + server_->address());
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("(scene cached)"), std::string::npos) << again.output;
  EXPECT_EQ(read_text(path("again.ijk")), read_text(path("local1.ijk")));
}

TEST_F(Process, RemoteCliSendsAWholeJsonSceneAndWritesByteIdenticalFiles) {
  start();
  // Analytic primitives, 1D curves, tubes, a subdivision cube and instances of a mesh file: the
  // CLI reads the scene as the local run does and sends every kind; the server must voxelize
  // exactly the same geometry (a kind dropped or a dimension lost changes the files).
  test::write_text(path("tet.off"), test::kInstancedOff);
  const std::string scene = test::write_text(path("mixed.json"), test::kMixedScene);
  const std::string flags[] = {"--resolution 96",
                               "--resolution 80 --target tunnel-free-26 --upload",
                               "--resolution 70 --target edges --tile 32"};
  int n = 0;
  for (const std::string& f : flags) {
    const std::string tag = "scene" + std::to_string(n++);
    std::string local_outs, remote_outs;
    for (const char* ext : {".ply", ".ijk", ".binvox", ".vox"}) {
      local_outs += " -o " + path(tag + "_local" + ext);
      remote_outs += " -o " + path(tag + "_remote" + ext);
    }
    const CmdRun local = cli("voxelize " + scene + " " + f + local_outs);
    ASSERT_EQ(local.code, 0) << local.output;
    const CmdRun remote =
        cli("voxelize " + scene + " " + f + remote_outs + " --server " + server_->address());
    ASSERT_EQ(remote.code, 0) << remote.output;
    EXPECT_NE(remote.output.find(f.find("--upload") != std::string::npos ? "(scene uploaded)"
                                                                         : "(scene inline)"),
              std::string::npos)
        << remote.output;
    for (const char* ext : {".ply", ".ijk", ".binvox", ".vox"}) {
      const std::string a = read_text(path(tag + "_local" + ext)),
                        b = read_text(path(tag + "_remote" + ext));
      EXPECT_GT(a.size(), 100u) << f << ext;
      EXPECT_TRUE(a == b) << f << ": " << ext << " differs";
    }
  }
  // A bad scene is named by the local reader before anything is sent.
  const std::string bad = test::write_text(
      path("bad.json"),
      R"({"geometry": [{"type": "curves", "basis": "linear", "points": [0, 0, 0, 1], "segments": [3]}]})");
  const CmdRun r = cli("voxelize " + bad + " --resolution 16 -o " + path("bad.ijk") + " --server " +
                       server_->address());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("segments[0] = 3"), std::string::npos) << r.output;
}

TEST_F(Process, RemoteRasterizeWritesByteIdenticalFilesToTheLocalRun) {
  start();
  const std::string paths = test::write_text(path("paths.json"), R"({"paths": [
    {"d": "M 3.5 4 L 180 20 L 60 120 Z", "color": "#ff8000"},
    {"commands": [["M", 10, 140], ["Q", 90, 20, 190, 130], ["C", 150, 60, 40, 60, 12, 100]]},
    {"d": "M 100 75 A 40 25 30 1 1 140 60", "stroke_width": 0.5, "color": [0, 200, 50]},
    {"d": "M 20 20 L 80 20 L 80 80 L 20 80 Z M 35 35 L 65 35 L 65 65 L 35 65 Z",
     "fill": "evenodd", "stroke": false},
    {"d": "M 120 100 C 150 140 170 90 195 145", "stroke_width": 4.5, "cap": "round"}]})");
  const std::string flags[] = {"--size 200x150", "--size 160 --target foam-2d --seed 3 --color",
                               "--size 200x150 --target center", "--size 90 --paint stroke"};
  int n = 0;
  for (const std::string& f : flags) {
    const std::string tag = "r" + std::to_string(n++);
    const CmdRun local = cli("rasterize " + paths + " " + f + " -o " + path(tag + "_local.txt") +
                             " -o " + path(tag + "_local.png"));
    ASSERT_EQ(local.code, 0) << local.output;
    const CmdRun remote =
        cli("rasterize " + paths + " " + f + " -o " + path(tag + "_remote.txt") + " -o " +
            path(tag + "_remote.png") + " --server " + server_->address());
    ASSERT_EQ(remote.code, 0) << remote.output;
    for (const char* ext : {".txt", ".png"}) {
      const std::string a = read_text(path(tag + "_local" + ext)),
                        b = read_text(path(tag + "_remote" + ext));
      EXPECT_GT(a.size(), 50u) << f << ext;
      EXPECT_TRUE(a == b) << f << ": " << ext << " differs";
    }
  }
  // A server limit becomes the CLI's exit code 3 with the server's message.
  server_.reset();
  start({"--max-raster-pixels", "1000"});
  const CmdRun over = cli("rasterize " + paths + " --size 200x150 -o " + path("over.txt") +
                          " --server " + server_->address());
  EXPECT_EQ(over.code, 3) << over.output;
  EXPECT_NE(over.output.find("--max-raster-pixels"), std::string::npos) << over.output;
}

TEST_F(Process, PythonClientDecodesTheSameVoxelsAsTheCppClient) {
  start();
  for (const std::string& flags :
       {std::string("--resolution 100 --target edges"), std::string("--resolution 128 --upload"),
        std::string("--resolution 72 --target foam")}) {
    const std::string mesh = test::testdata_path(
        flags.find("edges") != std::string::npos ? "fandisk.off" : "bunny00.off");
    const CmdRun py = shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
                            TOPOVOX_PYTHON_STUBS + " --server " + server_->address() + " " + mesh +
                            " " + flags + " -o " + path("py.ijk"));
    ASSERT_EQ(py.code, 0) << py.output;
    std::string cpp_flags = flags;
    const CmdRun cpp = cli("voxelize " + mesh + " " + cpp_flags + " -o " + path("cpp.ijk") +
                           " --server " + server_->address());
    ASSERT_EQ(cpp.code, 0) << cpp.output;
    const std::string a = read_text(path("py.ijk")), b = read_text(path("cpp.ijk"));
    EXPECT_GT(a.size(), 1000u);
    EXPECT_TRUE(a == b) << flags << ": the Python client decoded other voxels";
  }
}

TEST_F(Process, HealthAndServerErrorsBecomeClearMessages) {
  // One limit from a flag, one from the environment.
  setenv("TOPOVOX_SERVER_MAX_GRID_DIM", "300", 1);
  start({"--max-triangles", "1000"});
  unsetenv("TOPOVOX_SERVER_MAX_GRID_DIM");
  CmdRun r = cli("health --server " + server_->address());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("SERVING"), std::string::npos) << r.output;
  r = cli("voxelize " + test::testdata_path("bunny00.off") + " -r 64 -o " + path("x.ijk") +
          " --server " + server_->address());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("over a server limit"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--max-triangles"), std::string::npos) << r.output;
  r = cli("voxelize " + test::testdata_path("fandisk.off") + " -r 64 -o " + path("x.ijk") +
          " --server " + server_->address());
  EXPECT_EQ(r.code, 3) << r.output;  // fandisk has 12,946 triangles
  const std::string box = dir_.file("box.off");
  test::write_text(box,
                   "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                   "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n");
  r = cli("voxelize " + box + " -r 500 -o " + path("x.ijk") + " --server " + server_->address());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("--max-grid-dim 300"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("x.ijk"))) << "a failed run left an output";
  r = cli("voxelize " + box + " -r 50 -o " + path("x.ijk") + " --server " + server_->address() +
          " --stats-json " + path("stats.json"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(read_text(path("stats.json")).find("\"voxels\": "), std::string::npos);
  // Nobody listening.
  server_->signal(SIGKILL);
  server_->wait_exit(5);
  r = cli("health --server " + server_->address() + " --timeout 2");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("unavailable"), std::string::npos) << r.output;
}

TEST_F(Process, ReflectionListsTheServicesAndServesTheirDescriptors) {
  start();
  const std::string script = dir_.file("reflect.py");
  test::write_text(script,
                   "import sys\n"
                   "sys.path.insert(0, sys.argv[1])\n"
                   "import grpc, reflection_pb2 as r, reflection_pb2_grpc as g\n"
                   "stub = g.ServerReflectionStub(grpc.insecure_channel(sys.argv[2]))\n"
                   "ask = lambda **kw: next(stub.ServerReflectionInfo(iter(["
                   "r.ServerReflectionRequest(**kw)])))\n"
                   "for s in ask(list_services='').list_services_response.service:\n"
                   "    print('service', s.name)\n"
                   "d = ask(file_containing_symbol='topovox.v1.Voxelizer')\n"
                   "print('descriptors', len(d.file_descriptor_response.file_descriptor_proto))\n");
  const CmdRun r =
      shell("/usr/bin/python3 " + script + " " + TOPOVOX_PYTHON_STUBS + " " + server_->address());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("service topovox.v1.Voxelizer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("service grpc.health.v1.Health"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("descriptors 0"), std::string::npos) << r.output;
}

TEST_F(Process, SigtermFinishesJobsInFlightRefusesNewOnesAndExitsZero) {
  start({"--drain-seconds", "60"});
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  // Two jobs of about a second together, both streaming when SIGTERM arrives.
  v1::VoxelizeRequest req;
  *req.mutable_scene() = wire::scene_to_proto({bunny});
  req.mutable_grid()->set_resolution(512);
  req.set_target("foam");
  req.mutable_options()->set_tile_size(32);
  struct InFlight {
    std::unique_ptr<v1::Voxelizer::Stub> stub = nullptr;
    grpc::ClientContext ctx;
    std::unique_ptr<grpc::ClientReader<v1::VoxelizeResponse>> reader;
  };
  std::array<InFlight, 2> jobs;
  for (InFlight& j : jobs) {
    j.stub = test::voxelizer_stub(server_->port());
    j.reader = j.stub->Voxelize(&j.ctx, req);
    v1::VoxelizeResponse msg;
    ASSERT_TRUE(j.reader->Read(&msg));
    ASSERT_TRUE(msg.has_header());
  }
  server_->signal(SIGTERM);

  // Health turns NOT_SERVING; new work is refused with UNAVAILABLE.
  grpc::ChannelArguments args;
  args.SetInt("grpc.use_local_subchannel_pool", 1);
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args));
  grpc::health::v1::HealthCheckResponse::ServingStatus status =
      grpc::health::v1::HealthCheckResponse::SERVING;
  // Bounded generously: the server may get little CPU on a loaded machine.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (status == grpc::health::v1::HealthCheckResponse::SERVING &&
         std::chrono::steady_clock::now() < until) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckResponse resp;
    if (health->Check(&ctx, {}, &resp).ok()) status = resp.status();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(status, grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  auto late_stub = test::voxelizer_stub(server_->port());
  const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  v1::VoxelizeRequest late;
  *late.mutable_scene() = wire::scene_to_proto({box});
  late.mutable_grid()->set_resolution(16);
  const test::RemoteResult refused = test::voxelize_remote(*late_stub, late, 10);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << refused.status.error_message();

  // The jobs in flight run to the end with their whole result.
  for (InFlight& j : jobs) {
    v1::VoxelizeResponse msg;
    uint64_t bricks = 0, summary_bricks = 0;
    bool summary = false;
    while (j.reader->Read(&msg)) {
      if (msg.has_chunk()) bricks += uint64_t(msg.chunk().brick_coords_size() / 3);
      if (msg.has_summary()) {
        summary = true;
        summary_bricks = msg.summary().bricks();
      }
    }
    const grpc::Status s = j.reader->Finish();
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_TRUE(summary);
    EXPECT_EQ(bricks, summary_bricks);
    EXPECT_GT(bricks, 10000u);
  }
  EXPECT_EQ(server_->wait_exit(30), 0) << read_text(dir_.file("log"));
  const std::string log = read_text(dir_.file("log"));
  EXPECT_NE(log.find("SIGTERM: draining"), std::string::npos) << log;
  // The late call went through client::open_channel, whose retry policy repeats a call refused
  // UNAVAILABLE before any response twice: the server saw it three times.
  size_t refusals = 0;
  for (size_t at = log.find("status=UNAVAILABLE"); at != std::string::npos;
       at = log.find("status=UNAVAILABLE", at + 1))
    ++refusals;
  EXPECT_EQ(refusals, 3u) << log;
}

}  // namespace
}  // namespace topovox

namespace topovox {
namespace {

TEST_F(Process, SigtermCancelsJobsStillRunningAfterTheGracePeriodAndExitsZero) {
  start({"--drain-seconds", "0.3"});
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  v1::VoxelizeRequest req;  // several seconds of work
  *req.mutable_scene() = wire::scene_to_proto({bunny});
  req.mutable_grid()->set_resolution(768);
  req.set_target("tunnel-free-26");
  req.mutable_options()->set_rays(v1::RAYS_SHORT);
  req.mutable_options()->set_tile_size(32);
  auto stub = test::voxelizer_stub(server_->port());
  grpc::ClientContext ctx;
  auto reader = stub->Voxelize(&ctx, req);
  v1::VoxelizeResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  ASSERT_TRUE(msg.has_header());
  const auto t0 = std::chrono::steady_clock::now();
  server_->signal(SIGTERM);
  while (reader->Read(&msg)) {
  }
  const grpc::Status s = reader->Finish();
  EXPECT_FALSE(s.ok()) << "the job cannot have finished within the grace period";
  EXPECT_EQ(server_->wait_exit(20), 0) << read_text(dir_.file("log"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_NE(read_text(dir_.file("log")).find("grace period over"), std::string::npos);
}

}  // namespace
}  // namespace topovox
