// `topovox voxelize --server A,B,C --shards K` against three real topovox-server processes on
// loopback: the regions merge into files identical to the in-process run's, also when a server
// is SIGKILLed while it holds a region or stops answering (SIGSTOP) in the middle of its stream.
#include <gtest/gtest.h>
#include <signal.h>

#include <functional>
#include <memory>
#include <thread>

#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/tcp_relay.h"
#include "support/test_meshes.h"

namespace topovox {
namespace {

using test::CmdRun;
using test::read_text;
using test::shell;

CmdRun cli(const std::string& args) {
  return shell(std::string(TOPOVOX_CLI) + " " + args);
}

class Shards : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 3; ++i) {
      servers_.push_back(std::make_unique<test::ServerProcess>(
          TOPOVOX_SERVER_BIN, std::vector<std::string>{"--threads", "1"},
          dir_.file("log" + std::to_string(i))));
      ASSERT_GT(servers_.back()->port(), 0) << read_text(dir_.file("log" + std::to_string(i)));
    }
  }
  std::string list() const {
    return servers_[0]->address() + "," + servers_[1]->address() + "," + servers_[2]->address();
  }
  std::string path(const std::string& name) const { return dir_.file(name); }
  test::ScratchDir dir_{"shard"};
  std::vector<std::unique_ptr<test::ServerProcess>> servers_;
};

TEST_F(Shards, RegionsOnThreeServersMergeIntoTheLocalFiles) {
  struct Case {
    std::string mesh, flags;
    int shards;
  };
  const Case cases[] = {
      {"bunny00.off", "--resolution 150 --tile 32", 5},
      {"fandisk.off", "--resolution 100 --target tunnel-free-26 --tile 16", 3},
      {"elephant.off", "--resolution 90 --target crosshair --fill --tile 32 --upload", 7},
      {"bunny00.off", "--resolution 40", 4},  // one tile: one region
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string mesh = test::testdata_path(c.mesh), tag = std::to_string(n++);
    const CmdRun local = cli("voxelize " + mesh + " " + c.flags + " -o " +
                             path("l" + tag + ".ijk") + " -o " + path("l" + tag + ".binvox"));
    ASSERT_EQ(local.code, 0) << local.output;
    const CmdRun remote = cli("voxelize " + mesh + " " + c.flags + " -o " +
                              path("r" + tag + ".ijk") + " -o " + path("r" + tag + ".binvox") +
                              " --server " + list() + " --shards " + std::to_string(c.shards));
    ASSERT_EQ(remote.code, 0) << remote.output;
    EXPECT_NE(remote.output.find("on 3 servers (0 retried)"), std::string::npos) << remote.output;
    for (const char* ext : {".ijk", ".binvox"}) {
      const std::string a = read_text(path("l" + tag + ext)), b = read_text(path("r" + tag + ext));
      EXPECT_FALSE(a.empty());
      EXPECT_TRUE(a == b) << c.mesh << " " << c.flags << " " << ext << " differs";
    }
  }
}

TEST_F(Shards, ARegionOnAKilledServerIsRetriedElsewhereAndTheResultIsExact) {
  const std::string mesh = test::testdata_path("bunny00.off"),
                    flags = " --resolution 200 --tile 32 -o ";
  const CmdRun local = cli("voxelize " + mesh + flags + path("local.ijk"));
  ASSERT_EQ(local.code, 0) << local.output;
  // Server 1 is stopped, so the region sent to it is certainly in flight when it is killed.
  servers_[1]->signal(SIGSTOP);
  CmdRun remote{-1, {}};
  std::thread job([&] {
    remote = cli("voxelize " + mesh + flags + path("remote.ijk") + " --server " + list() +
                 " --shards 6");
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  servers_[1]->signal(SIGKILL);
  job.join();
  ASSERT_EQ(remote.code, 0) << remote.output;
  EXPECT_NE(remote.output.find("retrying elsewhere"), std::string::npos) << remote.output;
  EXPECT_EQ(remote.output.find("(0 retried)"), std::string::npos) << remote.output;
  EXPECT_TRUE(read_text(path("local.ijk")) == read_text(path("remote.ijk")));

  // With every server gone, the error names the region and the server.
  servers_[0]->signal(SIGKILL);
  servers_[2]->signal(SIGKILL);
  const CmdRun dead = cli("voxelize " + mesh + flags + path("dead.ijk") + " --server " + list() +
                          " --shards 2 --deadline 5");
  EXPECT_NE(dead.code, 0);
  EXPECT_NE(dead.output.find("failed on every server"), std::string::npos) << dead.output;
}

// The victim (server 1) sits behind a relay that passes its first 64 KiB to the CLI and then
// holds the rest: when the victim is stopped or killed, its stream is certainly under way (the
// CLI has decoded chunks of it) and certainly unfinished, however loaded the machine.
class ShardsWithAVictim : public Shards {
 protected:
  static constexpr uint64_t kPassedBytes = 64 << 10;
  void SetUp() override {
    Shards::SetUp();
    servers_[1] = std::make_unique<test::ServerProcess>(
        TOPOVOX_SERVER_BIN, std::vector<std::string>{"--threads", "1", "--chunk-kib", "4"},
        path("victim.log"));
    ASSERT_GT(servers_[1]->port(), 0);
    relay_ = std::make_unique<test::TcpRelay>(servers_[1]->port(), kPassedBytes);
    ASSERT_GT(relay_->port(), 0);
  }
  std::string list_through_relay() const {
    return servers_[0]->address() + "," + relay_->address() + "," + servers_[2]->address();
  }
  // Runs the CLI on `flags` in the background, waits until the victim's stream is under way,
  // does `attack` to the victim, lets the relay go on and returns the CLI's run. `timeout 120`:
  // a CLI that hangs fails the test instead of the test hanging.
  CmdRun run_and_attack(const std::string& flags, const std::function<void()>& attack) {
    CmdRun remote{-1, {}};
    std::thread job([&] { remote = shell("timeout 120 " + std::string(TOPOVOX_CLI) + flags); });
    EXPECT_TRUE(relay_->wait_downstream(kPassedBytes, 60)) << "the victim never streamed";
    attack();
    relay_->release();
    job.join();
    return remote;
  }
  std::unique_ptr<test::TcpRelay> relay_;
};

TEST_F(ShardsWithAVictim, AServerKilledMidStreamLosesNoVoxelsAndAddsNone) {
  // Whatever the victim had sent is thrown away and its region recomputed elsewhere.
  const std::string mesh = test::testdata_path("bunny00.off"),
                    flags = " --resolution 400 --tile 16 -o ";
  const CmdRun local = cli("voxelize " + mesh + flags + path("local.ijk"));
  ASSERT_EQ(local.code, 0) << local.output;
  const CmdRun remote = run_and_attack(" voxelize " + mesh + flags + path("remote.ijk") +
                                           " --server " + list_through_relay() + " --shards 3",
                                       [&] { servers_[1]->signal(SIGKILL); });
  ASSERT_EQ(remote.code, 0) << remote.output;
  EXPECT_TRUE(read_text(path("remote.ijk")) == read_text(path("local.ijk")));
  EXPECT_NE(remote.output.find("retrying elsewhere"), std::string::npos) << remote.output;
  EXPECT_EQ(remote.output.find("after 0 bricks"), std::string::npos)
      << "the victim was killed before it streamed: " << remote.output;
}

TEST_F(ShardsWithAVictim, AServerStoppedMidStreamIsGivenUpAndItsRegionRetriedElsewhere) {
  // SIGSTOP: the connection stays open and silent. The attempt is given up after
  // --stall-seconds (the run's --deadline is far off) and the region recomputed elsewhere.
  // 10 s, not less: before its first 64 KiB the victim (one thread, under ASan on a loaded
  // machine) may itself be silent for seconds in the job's setup, and a stall there gives it up
  // before the relay has seen its stream under way.
  const std::string mesh = test::testdata_path("bunny00.off"),
                    flags = " --resolution 400 --tile 16 -o ";
  const CmdRun local = cli("voxelize " + mesh + flags + path("local.ijk"));
  ASSERT_EQ(local.code, 0) << local.output;
  const CmdRun remote =
      run_and_attack(" voxelize " + mesh + flags + path("remote.ijk") + " --server " +
                         list_through_relay() + " --shards 3 --stall-seconds 10 --deadline 200",
                     [&] { servers_[1]->signal(SIGSTOP); });
  ASSERT_EQ(remote.code, 0) << remote.output;
  EXPECT_TRUE(read_text(path("remote.ijk")) == read_text(path("local.ijk")));
  EXPECT_NE(remote.output.find("sent nothing for 10 s (--stall-seconds)"), std::string::npos)
      << remote.output;
  EXPECT_NE(remote.output.find("retrying elsewhere"), std::string::npos) << remote.output;
  // The other servers still serve.
  const CmdRun after =
      cli("voxelize " + mesh + " --resolution 40 -o " + path("after.ijk") + " --server " +
          servers_[0]->address() + "," + servers_[2]->address() + " --shards 2");
  EXPECT_EQ(after.code, 0) << after.output;
  servers_[1]->signal(SIGCONT);
}

TEST_F(Shards, BadServerListsAndShardCountsNameTheFlag) {
  const std::string mesh = test::testdata_path("bunny00.off");
  CmdRun r = cli("voxelize " + mesh + " -o " + path("x.ijk") + " --server " +
                 servers_[0]->address() + ",nohost --shards 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--server: 'nohost' is not HOST:PORT"), std::string::npos) << r.output;
  r = cli("voxelize " + mesh + " -o " + path("x.ijk") + " --shards 0 --server " + list());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--shards: 0 is outside"), std::string::npos) << r.output;
  r = cli("voxelize " + mesh + " -o " + path("x.ijk") + " --shards 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--shards: only with --server"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace topovox
