// topovox-load against a real topovox-server: the JSON report's counts, status codes and
// per-scenario figures are consistent with the scenario it was given.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "../../client/load/histogram.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/test_meshes.h"

namespace topovox {
namespace {

using json = nlohmann::json;
using test::CmdRun;
using test::read_text;
using test::shell;

uint64_t code(const json& report, const char* name) {
  const json& d = report["statusCodeDistribution"];
  return d.contains(name) ? d[name].get<uint64_t>() : 0;
}

TEST(LoadHistogram, PercentilesAreWithinATenthOfAPercentAndBucketsAreContiguous) {
  load::Histogram h;
  for (uint64_t v = 1; v <= 1000000; ++v) h.record(v * 1000);  // 1 us .. 1 s, uniform
  EXPECT_EQ(h.count(), 1000000u);
  EXPECT_EQ(h.min(), 1000u);
  EXPECT_EQ(h.max(), 1000000000u);
  EXPECT_EQ(h.percentile(100), 1000000000u);
  for (double p : {50.0, 90.0, 99.0, 99.9}) {
    const double want = p / 100 * 1e9, got = double(h.percentile(p));
    EXPECT_NEAR(got, want, want * 1e-3) << "p" << p;
  }
  EXPECT_NEAR(h.mean(), 500000500.0, 1.0);
  // Every value falls in the bucket whose range holds it; buckets tile the integers.
  for (uint64_t v : {0ull, 1ull, 2047ull, 2048ull, 2049ull, 4095ull, 4096ull, 123456789ull,
                     (1ull << 40) + 12345}) {
    const size_t i = load::Histogram::index(v);
    EXPECT_GE(load::Histogram::upper(i), v) << v;
    if (i > 0) {
      EXPECT_LT(load::Histogram::upper(i - 1), v) << v;
    }
  }
  load::Histogram a, b;
  a.record(5);
  b.record(7000);
  a.merge(b);
  EXPECT_EQ(a.count(), 2u);
  EXPECT_EQ(a.percentile(50), 5u);
  EXPECT_EQ(a.percentile(100), 7000u);
}

class Load : public ::testing::Test {
 protected:
  void start(int n) {
    for (int i = 0; i < n; ++i) {
      servers_.push_back(std::make_unique<test::ServerProcess>(
          TOPOVOX_SERVER_BIN, std::vector<std::string>{"--threads", "1"},
          dir_.file("log" + std::to_string(i))));
      ASSERT_GT(servers_.back()->port(), 0);
    }
  }
  json run(const std::string& args) {
    const CmdRun r = shell(std::string(TOPOVOX_LOAD_BIN) + " --json --quiet " + args + " 2>" +
                           dir_.file("stderr"));
    EXPECT_EQ(r.code, 0) << r.output << read_text(dir_.file("stderr"));
    try {
      return json::parse(r.output);
    } catch (const json::exception& e) {
      ADD_FAILURE() << "not JSON: " << r.output;
      return json::object();
    }
  }
  test::ScratchDir dir_{"load"};
  std::vector<std::unique_ptr<test::ServerProcess>> servers_;
};

// A number of calls, not a duration: on a loaded machine (or under ASan) one second held too few
// calls for every mode to occur.
TEST_F(Load, ScenarioMixOfTwoHundredCallsReportsConsistentCountsAndStatusCodes) {
  start(1);
  const std::string scenario = dir_.file("scenario.json");
  std::ofstream(scenario) << R"({"meshes": [{"name": "tri", "builtin": "triangle"},
      {"name": "bunny", "path": ")"
                          << test::testdata_path("bunny00.off") << R"("}],
    "requests": [{"name": "small", "mesh": "tri", "resolution": 16, "weight": 4},
                 {"name": "bunny", "mesh": "bunny", "resolution": 48, "weight": 1,
                  "chunk_bytes": 1000},
                 {"name": "corner", "mesh": "bunny", "resolution": 48, "weight": 1,
                  "region": [0, 0, 0, 16, 16, 16]}],
    "invalid_fraction": 0.25, "cancel_fraction": 0.1, "slow_reader_fraction": 0.1,
    "slow_reader_ms": 1})";
  const json r = run("--server " + servers_[0]->address() + " --scenario " + scenario +
                     " --total 200 --concurrency 4 --warmup 0.2");
  ASSERT_TRUE(r.contains("count")) << r.dump();
  const uint64_t count = r["count"];
  EXPECT_EQ(count, 200u);
  uint64_t sum = 0;
  for (auto& [k, v] : r["statusCodeDistribution"].items()) sum += v.get<uint64_t>();
  EXPECT_EQ(sum, count);
  // Every invalid request (and only those) is INVALID_ARGUMENT; cancelled ones end CANCELLED
  // (or OK when the stream had finished first); nothing else fails.
  EXPECT_GT(r["invalidRequests"].get<uint64_t>(), 0u);
  EXPECT_EQ(code(r, "InvalidArgument"), r["invalidRequests"].get<uint64_t>());
  EXPECT_GT(code(r, "Canceled"), 0u);
  EXPECT_LE(code(r, "Canceled"), r["cancelledRequests"].get<uint64_t>());
  EXPECT_EQ(code(r, "OK") + code(r, "Canceled") + code(r, "InvalidArgument"), count);
  EXPECT_GT(r["slowReaders"].get<uint64_t>(), 0u);
  const double fraction = double(r["invalidRequests"].get<uint64_t>()) / double(count);
  EXPECT_GT(fraction, 0.1);
  EXPECT_LT(fraction, 0.45);
  EXPECT_NE(r["errorDistribution"].dump().find("grid.resolution"), std::string::npos);
  // Per scenario: the counts add up; the multi-chunk kind has inter-chunk gaps; percentiles are
  // ordered and bounded by the slowest call.
  uint64_t per = 0;
  for (const char* name : {"small", "bunny", "corner"}) {
    ASSERT_TRUE(r["scenarios"].contains(name)) << name;
    per += r["scenarios"][name]["count"].get<uint64_t>();
  }
  EXPECT_EQ(per, count);
  EXPECT_GT(r["scenarios"]["bunny"]["interChunkGap"]["count"].get<uint64_t>(), 0u);
  EXPECT_GT(r["scenarios"]["bunny"]["chunks"].get<uint64_t>(),
            r["scenarios"]["bunny"]["count"].get<uint64_t>());
  const json& lat = r["latencyDistribution"];
  ASSERT_EQ(lat.size(), 5u);
  for (size_t i = 1; i < lat.size(); ++i)
    EXPECT_LE(lat[i - 1]["latency"].get<uint64_t>(), lat[i]["latency"].get<uint64_t>());
  EXPECT_EQ(lat[4]["latency"].get<uint64_t>(), r["slowest"].get<uint64_t>());
  EXPECT_GT(r["mbPerSecond"].get<double>(), 0);
  EXPECT_NEAR(r["rps"].get<double>() * double(r["total"].get<uint64_t>()) / 1e9, double(count),
              1.0);
}

TEST_F(Load, OpenLoopTotalOverThreeServersWithRoundRobin) {
  start(3);
  const std::string list =
      servers_[0]->address() + "," + servers_[1]->address() + "," + servers_[2]->address();
  const json r = run("--server " + list + " --rps 200 --total 150 --concurrency 8");
  ASSERT_TRUE(r.contains("count")) << r.dump();
  EXPECT_EQ(r["count"].get<uint64_t>(), 150u);
  EXPECT_EQ(code(r, "OK"), 150u);
  // 150 calls at 200/s start over 0.75 s: the run cannot be much shorter.
  EXPECT_GT(double(r["total"].get<uint64_t>()) / 1e9, 0.7);
  // round_robin: every replica served calls (each logs one line per Voxelize).
  for (int i = 0; i < 3; ++i) {
    const std::string log = read_text(dir_.file("log" + std::to_string(i)));
    EXPECT_NE(log.find("rpc=Voxelize"), std::string::npos) << "server " << i << " got no call";
  }
}

TEST_F(Load, BadFlagsAndScenariosNameTheField) {
  start(1);
  const std::string bin = std::string(TOPOVOX_LOAD_BIN) + " --server " + servers_[0]->address();
  CmdRun r = shell(bin + " --total 5 --duration 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--total and --duration"), std::string::npos) << r.output;
  const std::string bad = dir_.file("bad.json");
  std::ofstream(bad) << R"({"meshes": [{"name": "t", "builtin": "triangle"}],
    "requests": [{"mesh": "t", "resolution": 8}], "invalid_fraction": 1.5})";
  r = shell(bin + " --scenario " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("invalid_fraction must be in [0, 1]"), std::string::npos) << r.output;
  std::ofstream(bad) << R"({"meshes": [{"name": "t", "builtin": "triangle"}],
    "requests": [{"mesh": "nope"}]})";
  r = shell(bin + " --scenario " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("requests[0].mesh: 'nope'"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace topovox
