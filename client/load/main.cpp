// topovox-load: a load generator for topovox-server (closed and open loop, scenario mixes,
// streaming metrics, ghz-like JSON report). See `topovox-load --help`.
#include <grpcpp/grpcpp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../cli_args.h"
#include "histogram.h"
#include "topovox/io/mesh_io.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/scene.h"

namespace topovox::load {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

constexpr const char* kUsage = R"(topovox-load: load generator for topovox-server

usage: topovox-load --server HOST:PORT[,HOST:PORT...] [options]

  --server LIST          servers; several are spread with gRPC round_robin (one name that
                         resolves to several addresses, e.g. a headless Service, works too)
  --connections N        gRPC channels (TCP connections per server) to spread calls over (1)
  --concurrency C        closed loop: C calls in flight; open loop: at most C in flight (10)
  --total N              measured calls (closed or open loop)
  --duration S           measured seconds (default 10 when --total is not given)
  --rps R                open loop: calls start at R per second; latency counts from the
                         intended start, so queueing in the client is not hidden
  --warmup S             seconds of calls before measuring (not reported; default 0)
  --timeout S            each call's deadline (default 30)
  --scenario FILE        JSON scenario (below); else one kind from --mesh/--resolution/--target
  --mesh FILE|triangle   the mesh of the default scenario (default: a single triangle)
  --resolution N         default scenario's resolution (16)
  --target NAME          default scenario's target (crosshair)
  --seed N               random choices (1)
  --json                 print the report as JSON (ghz-like field names; durations in ns)
  --quiet                no live progress line

scenario file:
  {"meshes": [{"name": "bunny", "path": "bunny00.off"}, {"name": "tri", "builtin": "triangle"}],
   "requests": [{"name": "small", "mesh": "tri", "resolution": 16, "target": "crosshair",
                 "weight": 8, "region": [0, 0, 0, 8, 8, 8], "chunk_bytes": 0}, ...],
   "invalid_fraction": 0.1, "cancel_fraction": 0.05, "slow_reader_fraction": 0.05,
   "slow_reader_ms": 2}
  Meshes are uploaded once to every server and requested by id. Invalid requests ask for
  resolution 0 (INVALID_ARGUMENT); cancelled ones are cancelled after 0-2 received messages;
  slow readers sleep slow_reader_ms before each read.
)";

[[noreturn]] void usage_error(const std::string& m) {
  throw Error(StatusCode::kInvalidArgument, m);
}

struct MeshSpec {
  std::string name;
  std::string bytes;  // serialized Scene
  std::string id;
};

struct Kind {
  std::string name, mesh, target = "crosshair";
  int64_t resolution = 16;
  double weight = 1;
  bool has_region = false;
  std::array<int64_t, 6> region{};
  uint32_t chunk_bytes = 0;
  size_t mesh_index = 0;
};

struct Scenario {
  std::vector<MeshSpec> meshes;
  std::vector<Kind> kinds;
  double invalid = 0, cancel = 0, slow = 0;
  int slow_ms = 2;
};

struct Options {
  std::vector<std::string> servers;
  int connections = 1, concurrency = 10;
  int64_t total = 0;
  double duration = 0, rps = 0, warmup = 0, timeout = 30;
  std::string scenario, mesh = "triangle", target = "crosshair";
  int64_t resolution = 16;
  uint64_t seed = 1;
  bool json = false, quiet = false;
};

Mesh builtin_mesh(const std::string& name) {
  Mesh m;
  m.name = name;
  if (name == "triangle") {
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0.5f};
    m.triangles = {0, 1, 2};
  } else if (name == "tetrahedron") {
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  } else {
    usage_error("builtin mesh '" + name + "': use triangle or tetrahedron");
  }
  return m;
}

MeshSpec make_mesh(const std::string& name, const Mesh& mesh) {
  MeshSpec s;
  s.name = name;
  s.bytes = wire::scene_to_proto({mesh}).SerializeAsString();
  s.id = wire::content_hash(s.bytes);
  return s;
}

Scenario load_scenario(const Options& o) {
  Scenario sc;
  if (o.scenario.empty()) {
    const Mesh m = o.mesh == "triangle" || o.mesh == "tetrahedron" ? builtin_mesh(o.mesh)
                                                                   : io::load_mesh(o.mesh);
    sc.meshes.push_back(make_mesh("mesh", m));
    Kind k;
    k.name = "default";
    k.mesh = "mesh";
    k.resolution = o.resolution;
    k.target = o.target;
    sc.kinds.push_back(k);
    return sc;
  }
  std::ifstream in(o.scenario);
  if (!in) usage_error("--scenario " + o.scenario + ": cannot open");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    usage_error("--scenario " + o.scenario + ": not JSON: " + e.what());
  }
  const std::string f = "--scenario " + o.scenario + ": ";
  auto fraction = [&](const char* key) {
    if (!j.contains(key)) return 0.0;
    if (!j[key].is_number()) usage_error(f + key + " must be a number");
    const double v = j[key].get<double>();
    if (!(v >= 0 && v <= 1)) usage_error(f + key + " must be in [0, 1]");
    return v;
  };
  try {
    if (!j.is_object() || !j.contains("meshes") || !j["meshes"].is_array() || j["meshes"].empty())
      usage_error(f + "meshes: give a non-empty array");
    const std::string dir = std::filesystem::path(o.scenario).parent_path().string();
    for (size_t i = 0; i < j["meshes"].size(); ++i) {
      const json& m = j["meshes"][i];
      const std::string at = f + "meshes[" + std::to_string(i) + "]";
      if (!m.contains("name") || !m["name"].is_string()) usage_error(at + ".name: required");
      Mesh mesh;
      if (m.contains("builtin"))
        mesh = builtin_mesh(m["builtin"].get<std::string>());
      else if (m.contains("path")) {
        std::string p = m["path"].get<std::string>();
        if (!p.empty() && p[0] != '/' && !dir.empty()) p = dir + "/" + p;
        mesh = io::load_mesh(p);
      } else
        usage_error(at + ": give path or builtin");
      sc.meshes.push_back(make_mesh(m["name"].get<std::string>(), mesh));
    }
    if (!j.contains("requests") || !j["requests"].is_array() || j["requests"].empty())
      usage_error(f + "requests: give a non-empty array");
    for (size_t i = 0; i < j["requests"].size(); ++i) {
      const json& r = j["requests"][i];
      const std::string at = f + "requests[" + std::to_string(i) + "]";
      Kind k;
      k.name = r.value("name", "request" + std::to_string(i));
      k.mesh = r.value("mesh", sc.meshes[0].name);
      k.mesh_index = sc.meshes.size();
      for (size_t m = 0; m < sc.meshes.size(); ++m)
        if (sc.meshes[m].name == k.mesh) k.mesh_index = m;
      if (k.mesh_index == sc.meshes.size())
        usage_error(at + ".mesh: '" + k.mesh + "' is not one of the meshes");
      k.resolution = r.value("resolution", int64_t{16});
      if (k.resolution < 1 || k.resolution > 16384)
        usage_error(at + ".resolution: must be in [1, 16384]");
      k.target = r.value("target", std::string("crosshair"));
      k.weight = r.value("weight", 1.0);
      if (!(k.weight > 0)) usage_error(at + ".weight: must be > 0");
      k.chunk_bytes = r.value("chunk_bytes", uint32_t{0});
      if (r.contains("region")) {
        const json& b = r["region"];
        if (!b.is_array() || b.size() != 6)
          usage_error(at + ".region: give [lo_x, lo_y, lo_z, hi_x, hi_y, hi_z]");
        for (size_t a = 0; a < 6; ++a) k.region[a] = b[a].get<int64_t>();
        k.has_region = true;
      }
      sc.kinds.push_back(k);
    }
    sc.invalid = fraction("invalid_fraction");
    sc.cancel = fraction("cancel_fraction");
    sc.slow = fraction("slow_reader_fraction");
    if (sc.invalid + sc.cancel + sc.slow > 1)
      usage_error(f + "invalid_fraction + cancel_fraction + slow_reader_fraction exceeds 1");
    sc.slow_ms = j.value("slow_reader_ms", 2);
    if (sc.slow_ms < 0 || sc.slow_ms > 10000) usage_error(f + "slow_reader_ms: in [0, 10000]");
  } catch (const json::exception& e) {
    usage_error(f + e.what());
  }
  return sc;
}

const char* code_name(grpc::StatusCode c) {  // as Go's codes.Code.String() (ghz)
  switch (c) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "Canceled";
    case grpc::StatusCode::UNKNOWN:
      return "Unknown";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "InvalidArgument";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DeadlineExceeded";
    case grpc::StatusCode::NOT_FOUND:
      return "NotFound";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "AlreadyExists";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PermissionDenied";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "ResourceExhausted";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FailedPrecondition";
    case grpc::StatusCode::ABORTED:
      return "Aborted";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OutOfRange";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "Unimplemented";
    case grpc::StatusCode::INTERNAL:
      return "Internal";
    case grpc::StatusCode::UNAVAILABLE:
      return "Unavailable";
    case grpc::StatusCode::DATA_LOSS:
      return "DataLoss";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "Unauthenticated";
    default:
      return "Unknown";
  }
}

struct Stats {
  Histogram latency, ttfc, gap;
  std::map<std::string, uint64_t> codes, errors;
  uint64_t count = 0, chunks = 0, bytes = 0, invalid = 0, cancelled = 0, slow = 0;
  void merge(const Stats& o) {
    latency.merge(o.latency);
    ttfc.merge(o.ttfc);
    gap.merge(o.gap);
    for (auto& [k, v] : o.codes) codes[k] += v;
    for (auto& [k, v] : o.errors) errors[k] += v;
    count += o.count;
    chunks += o.chunks;
    bytes += o.bytes;
    invalid += o.invalid;
    cancelled += o.cancelled;
    slow += o.slow;
  }
};

std::shared_ptr<grpc::Channel> channel(const std::string& target, int index) {
  grpc::ChannelArguments a;
  a.SetMaxReceiveMessageSize(64 << 20);
  a.SetLoadBalancingPolicyName("round_robin");
  a.SetInt("topovox.connection", index);  // distinct arguments: a channel of its own
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), a);
}

bool is_ipv4_address(const std::string& s) {
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos) return false;
  int parts = 0;
  for (size_t b = 0; b <= colon;) {
    size_t e = s.find('.', b);
    if (e == std::string::npos || e > colon) e = colon;
    if (e == b || e - b > 3) return false;
    for (size_t i = b; i < e; ++i)
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
    ++parts;
    b = e + 1;
  }
  return parts == 4;
}

double now_s(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

class Runner {
 public:
  Runner(const Options& o, const Scenario& sc) : o_(o), sc_(sc) {
    // Every listed IPv4 server behind one round_robin channel per connection; otherwise (names)
    // one channel per server and connection, each round_robin over what its name resolves to.
    bool all_ip = true;
    for (const std::string& s : o.servers) all_ip = all_ip && is_ipv4_address(s);
    std::vector<std::string> targets;
    if (all_ip && o.servers.size() > 1) {
      std::string t = "ipv4:";
      for (size_t i = 0; i < o.servers.size(); ++i) t += (i ? "," : "") + o.servers[i];
      targets.push_back(t);
    } else {
      targets = o.servers;
    }
    for (int c = 0; c < o.connections; ++c)
      for (const std::string& t : targets) stubs_.push_back(v1::Voxelizer::NewStub(channel(t, c)));
    for (const Kind& k : sc.kinds) total_weight_ += k.weight;
    stats_.resize(sc.kinds.size());
  }

  // Uploads every mesh once to every listed server (the scene cache is per replica).
  void upload() {
    for (const std::string& server : o_.servers) {
      auto stub = v1::Voxelizer::NewStub(channel(server, -1));
      for (const MeshSpec& m : sc_.meshes) upload_to(*stub, m, server);
    }
  }
  uint64_t uploads() const { return uploads_; }

  static void upload_to(v1::Voxelizer::Stub& stub, const MeshSpec& m, const std::string& server) {
    {
      {
        grpc::ClientContext ctx;
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
        v1::UploadSceneResponse resp;
        auto w = stub.UploadScene(&ctx, &resp);
        v1::UploadSceneRequest part;
        const size_t piece = size_t{1} << 20;
        for (size_t off = 0; off < m.bytes.size(); off += piece) {
          part.set_scene_part(m.bytes.substr(off, piece));
          if (!w->Write(part)) break;
        }
        w->WritesDone();
        const grpc::Status s = w->Finish();
        if (!s.ok())
          throw Error(StatusCode::kInternal, "--server " + server + ": uploading mesh '" + m.name +
                                                 "' failed: " + s.error_message());
        if (resp.scene_id() != m.id)
          throw Error(StatusCode::kInternal, "--server " + server + ": unexpected scene id");
      }
    }
  }

  // One phase: measured (record) or warm-up; ends after `total` calls (if > 0) or at `seconds`.
  void phase(bool record, int64_t total, double seconds) {
    const auto start = Clock::now();
    const auto end = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(seconds > 0 ? seconds : 1e9));
    std::atomic<int64_t> next{0};
    std::atomic<bool> stop{false};
    started_ = start;
    done_ = 0;
    std::vector<std::thread> workers;
    std::vector<Stats> local(size_t(o_.concurrency) * sc_.kinds.size());
    for (int w = 0; w < o_.concurrency; ++w)
      workers.emplace_back([&, w] {
        std::mt19937_64 rng(o_.seed * 1000003 + uint64_t(w) + (record ? 0 : 7777));
        while (!stop) {
          const int64_t i = next.fetch_add(1);
          if (total > 0 && i >= total) break;
          Clock::time_point intended = Clock::now();
          if (o_.rps > 0) {
            intended = start + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(double(i) / o_.rps));
            if (intended >= end) break;
            std::this_thread::sleep_until(intended);
          } else if (intended >= end) {
            break;
          }
          Stats* kinds = &local[size_t(w) * sc_.kinds.size()];
          one_call(rng, intended, i, kinds, record);
          ++done_;
        }
      });
    std::thread progress;
    if (!o_.quiet && isatty(2))
      progress = std::thread([&] {
        while (!stop) {
          std::this_thread::sleep_for(std::chrono::milliseconds(250));
          const double t = now_s(start);
          std::fprintf(stderr, "\r%s %6.1f s  %8lld calls  %8.0f calls/s   ",
                       record ? "load" : "warm-up", t, static_cast<long long>(done_.load()),
                       double(done_.load()) / std::max(1e-9, t));
        }
        std::fprintf(stderr, "\r%70s\r", "");
      });
    for (std::thread& t : workers) t.join();
    if (record) elapsed_ = now_s(start);
    stop = true;
    if (progress.joinable()) progress.join();
    if (record)
      for (size_t w = 0; w < size_t(o_.concurrency); ++w)
        for (size_t k = 0; k < sc_.kinds.size(); ++k)
          stats_[k].merge(local[w * sc_.kinds.size() + k]);
  }

  json report(double cpu_seconds) const {
    Stats all;
    for (const Stats& s : stats_) all.merge(s);
    json r = summary(all, elapsed_);
    r["date"] = date_;
    r["options"] = {{"servers", o_.servers},
                    {"concurrency", o_.concurrency},
                    {"connections", o_.connections},
                    {"rps", o_.rps},
                    {"total", o_.total},
                    {"duration", o_.duration},
                    {"warmup", o_.warmup},
                    {"scenario", o_.scenario},
                    {"loadBalancing", "round_robin"}};
    r["clientCpuSeconds"] = cpu_seconds;
    r["reuploads"] = uploads_.load();
    r["clientCpuPercent"] = 100.0 * cpu_seconds / std::max(1e-9, elapsed_);
    json per = json::object();
    for (size_t k = 0; k < sc_.kinds.size(); ++k)
      per[sc_.kinds[k].name] = summary(stats_[k], elapsed_);
    r["scenarios"] = per;
    return r;
  }
  void set_date(std::string d) { date_ = std::move(d); }
  double elapsed() const { return elapsed_; }

 private:
  static json distribution(const Histogram& h) {
    json d = json::array();
    for (double p : {50.0, 90.0, 99.0, 99.9, 100.0})
      d.push_back({{"percentage", p}, {"latency", h.percentile(p)}});
    return d;
  }
  static json summary(const Stats& s, double elapsed) {
    json r;
    r["count"] = s.count;
    r["total"] = uint64_t(elapsed * 1e9);
    r["average"] = uint64_t(s.latency.mean());
    r["fastest"] = s.latency.min();
    r["slowest"] = s.latency.max();
    r["rps"] = double(s.count) / std::max(1e-9, elapsed);
    r["latencyDistribution"] = distribution(s.latency);
    r["timeToFirstChunk"] = {{"count", s.ttfc.count()},
                             {"average", uint64_t(s.ttfc.mean())},
                             {"latencyDistribution", distribution(s.ttfc)}};
    r["interChunkGap"] = {{"count", s.gap.count()},
                          {"average", uint64_t(s.gap.mean())},
                          {"latencyDistribution", distribution(s.gap)}};
    r["chunks"] = s.chunks;
    r["bytes"] = s.bytes;
    r["chunksPerSecond"] = double(s.chunks) / std::max(1e-9, elapsed);
    r["mbPerSecond"] = double(s.bytes) / 1e6 / std::max(1e-9, elapsed);
    r["statusCodeDistribution"] = s.codes;
    r["errorDistribution"] = s.errors;
    r["invalidRequests"] = s.invalid;
    r["cancelledRequests"] = s.cancelled;
    r["slowReaders"] = s.slow;
    return r;
  }

  void one_call(std::mt19937_64& rng, Clock::time_point intended, int64_t i, Stats* kinds,
                bool record) {
    std::uniform_real_distribution<double> u(0, 1);
    double pick = u(rng) * total_weight_;
    size_t k = 0;
    while (k + 1 < sc_.kinds.size() && pick >= sc_.kinds[k].weight) pick -= sc_.kinds[k++].weight;
    const Kind& kind = sc_.kinds[k];
    const double mode = u(rng);
    const bool invalid = mode < sc_.invalid, cancel = !invalid && mode < sc_.invalid + sc_.cancel,
               slow = !invalid && !cancel && mode < sc_.invalid + sc_.cancel + sc_.slow;
    const int cancel_after = int(rng() % 3);

    v1::VoxelizeRequest req;
    req.set_scene_id(sc_.meshes[kind.mesh_index].id);
    req.set_target(kind.target);
    v1::GridRequest* g = req.mutable_grid();
    g->set_resolution(invalid ? 0 : kind.resolution);
    if (kind.has_region) {
      v1::VoxelBox* b = g->mutable_region();
      b->set_lo_x(kind.region[0]);
      b->set_lo_y(kind.region[1]);
      b->set_lo_z(kind.region[2]);
      b->set_hi_x(kind.region[3]);
      b->set_hi_y(kind.region[4]);
      b->set_hi_z(kind.region[5]);
    }
    if (kind.chunk_bytes) req.mutable_options()->set_max_chunk_bytes(kind.chunk_bytes);

    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(
                         std::chrono::duration<double>(o_.timeout)));
    auto& stub = *stubs_[size_t(i) % stubs_.size()];
    auto reader = stub.Voxelize(&ctx, req);
    bool header = false;
    if (cancel && cancel_after == 0) ctx.TryCancel();
    v1::VoxelizeResponse msg;
    int messages = 0;
    uint64_t chunks = 0, bytes = 0;
    Clock::time_point last{};
    std::vector<uint64_t> gaps;
    int64_t ttfc = -1;
    while (true) {
      if (slow) std::this_thread::sleep_for(std::chrono::milliseconds(sc_.slow_ms));
      if (!reader->Read(&msg)) break;
      const auto t = Clock::now();
      ++messages;
      bytes += msg.ByteSizeLong();
      header = header || msg.has_header();
      if (msg.has_chunk()) {
        if (chunks == 0)
          ttfc = std::chrono::duration_cast<std::chrono::nanoseconds>(t - intended).count();
        else
          gaps.push_back(
              uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(t - last).count()));
        last = t;
        ++chunks;
      }
      if (cancel && messages == cancel_after) ctx.TryCancel();
    }
    grpc::Status s = reader->Finish();
    if (s.error_code() == grpc::StatusCode::NOT_FOUND && !header && !invalid) {
      // A replica the upload did not reach (a name that resolves to several, e.g. a headless
      // Service): upload through this channel and call again; the latency includes both.
      ++uploads_;
      try {
        upload_to(stub, sc_.meshes[kind.mesh_index], "(by name)");
      } catch (const Error&) {  // the call below fails and is counted with its status
      }
      grpc::ClientContext again;
      again.set_deadline(ctx.deadline());
      auto r2 = stub.Voxelize(&again, req);
      while (r2->Read(&msg)) {
        bytes += msg.ByteSizeLong();
        if (msg.has_chunk()) {
          if (chunks == 0)
            ttfc = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - intended)
                       .count();
          ++chunks;
        }
      }
      s = r2->Finish();
    }
    const uint64_t ns = uint64_t(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - intended).count());
    if (!record) return;
    Stats& st = kinds[k];
    ++st.count;
    st.latency.record(ns);
    if (ttfc >= 0) st.ttfc.record(uint64_t(ttfc));
    for (uint64_t gp : gaps) st.gap.record(gp);
    st.chunks += chunks;
    st.bytes += bytes;
    st.invalid += invalid;
    st.cancelled += cancel;
    st.slow += slow;
    ++st.codes[code_name(s.error_code())];
    if (!s.ok()) {
      std::string m = std::string(code_name(s.error_code())) + ": " + s.error_message();
      if (m.size() > 160) m.resize(160);
      ++st.errors[m];
    }
  }

  const Options& o_;
  const Scenario& sc_;
  std::vector<std::unique_ptr<v1::Voxelizer::Stub>> stubs_;
  double total_weight_ = 0;
  std::vector<Stats> stats_;
  std::atomic<int64_t> done_{0};
  std::atomic<uint64_t> uploads_{0};
  Clock::time_point started_;
  double elapsed_ = 0;
  std::string date_;
};

Options parse(const std::vector<std::string>& args) {
  Options o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage_error(a + ": needs a value");
      return args[++i];
    };
    auto positive = [&](double v) {
      if (!(v > 0)) usage_error(a + ": must be > 0");
      return v;
    };
    if (a == "--server") {
      const std::string list = value();
      o.servers.clear();
      for (size_t b = 0;;) {
        const size_t e = std::min(list.find(',', b), list.size());
        const std::string one = list.substr(b, e - b);
        if (one.find(':') == std::string::npos)
          usage_error(a + ": '" + one + "' is not HOST:PORT (give HOST:PORT[,HOST:PORT...])");
        o.servers.push_back(one);
        if (e == list.size()) break;
        b = e + 1;
      }
    } else if (a == "--connections") {
      o.connections = int(cli::parse_int(a, value(), 1, 1024));
    } else if (a == "--concurrency" || a == "-c") {
      o.concurrency = int(cli::parse_int(a, value(), 1, 10000));
    } else if (a == "--total" || a == "-n") {
      o.total = cli::parse_int(a, value(), 1, int64_t{1} << 40);
    } else if (a == "--duration") {
      o.duration = positive(cli::parse_double(a, value()));
    } else if (a == "--rps") {
      o.rps = positive(cli::parse_double(a, value()));
    } else if (a == "--warmup") {
      o.warmup = cli::parse_double(a, value());
      if (o.warmup < 0) usage_error(a + ": must be >= 0");
    } else if (a == "--timeout") {
      o.timeout = positive(cli::parse_double(a, value()));
    } else if (a == "--scenario") {
      o.scenario = value();
    } else if (a == "--mesh") {
      o.mesh = value();
    } else if (a == "--resolution") {
      o.resolution = cli::parse_int(a, value(), 1, 16384);
    } else if (a == "--target") {
      o.target = value();
    } else if (a == "--seed") {
      o.seed = uint64_t(cli::parse_int(a, value(), 0, INT64_MAX));
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--quiet" || a == "-q") {
      o.quiet = true;
    } else {
      usage_error("unexpected argument '" + a + "' (see topovox-load --help)");
    }
  }
  if (o.servers.empty()) usage_error("--server HOST:PORT is required");
  if (o.total > 0 && o.duration > 0) usage_error("--total and --duration: give one of them");
  if (o.total == 0 && o.duration == 0) o.duration = 10;
  return o;
}

std::string ns_text(uint64_t ns) {
  char b[32];
  if (ns < 1000000)
    std::snprintf(b, sizeof b, "%.1f us", double(ns) / 1e3);
  else if (ns < 1000000000ull)
    std::snprintf(b, sizeof b, "%.2f ms", double(ns) / 1e6);
  else
    std::snprintf(b, sizeof b, "%.3f s", double(ns) / 1e9);
  return b;
}

void print_human(const json& r) {
  auto block = [](const std::string& name, const json& s) {
    std::printf("%s:\n  count %llu, %.1f calls/s, %.0f chunks/s, %.2f MB/s\n", name.c_str(),
                static_cast<unsigned long long>(s["count"].get<uint64_t>()), s["rps"].get<double>(),
                s["chunksPerSecond"].get<double>(), s["mbPerSecond"].get<double>());
    std::printf("  latency");
    for (const json& d : s["latencyDistribution"])
      std::printf("  p%g %s", d["percentage"].get<double>(), ns_text(d["latency"]).c_str());
    std::printf("\n  first chunk");
    for (const json& d : s["timeToFirstChunk"]["latencyDistribution"])
      std::printf("  p%g %s", d["percentage"].get<double>(), ns_text(d["latency"]).c_str());
    std::printf("\n  chunk gap");
    for (const json& d : s["interChunkGap"]["latencyDistribution"])
      std::printf("  p%g %s", d["percentage"].get<double>(), ns_text(d["latency"]).c_str());
    std::printf("\n  status");
    for (auto& [k, v] : s["statusCodeDistribution"].items())
      std::printf("  %s %llu", k.c_str(), static_cast<unsigned long long>(v.get<uint64_t>()));
    std::printf("\n");
    for (auto& [k, v] : s["errorDistribution"].items())
      std::printf("  error x%llu: %s\n", static_cast<unsigned long long>(v.get<uint64_t>()),
                  k.c_str());
  };
  block("all", r);
  if (r["scenarios"].size() > 1)
    for (auto& [k, v] : r["scenarios"].items()) block(k, v);
  std::printf("client CPU: %.2f s (%.0f%% of one core)\n", r["clientCpuSeconds"].get<double>(),
              r["clientCpuPercent"].get<double>());
}

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}

int run(const std::vector<std::string>& args) {
  const Options o = parse(args);
  const Scenario sc = load_scenario(o);
  Runner runner(o, sc);
  runner.upload();
  if (o.warmup > 0) runner.phase(false, 0, o.warmup);
  const double cpu0 = cpu_seconds();
  char date[64];
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  runner.set_date(date);
  runner.phase(true, o.total, o.duration);
  const json r = runner.report(cpu_seconds() - cpu0);
  if (o.json)
    std::printf("%s\n", r.dump(2).c_str());
  else
    print_human(r);
  return 0;
}

}  // namespace
}  // namespace topovox::load

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::fputs(topovox::load::kUsage, stdout);
    return 0;
  }
  try {
    return topovox::load::run(args);
  } catch (const topovox::Error& e) {
    std::fprintf(stderr, "topovox-load: error: %s\n", e.what());
    return e.code() == topovox::StatusCode::kInvalidArgument ? 2 : 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox-load: internal error: %s\n", e.what());
    return 4;
  }
}
