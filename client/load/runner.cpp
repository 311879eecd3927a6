// The load runner: workers that pick a kind by weight and a mode (valid, invalid, cancelled,
// slow reader), make the call and measure its stream.
#include "runner.h"

#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <thread>

#include "topovox/client/rpc.h"
#include "topovox/status.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/job.h"

namespace topovox::load {

namespace {

using Clock = Runner::Clock;

// A channel of its own per (target, connection): round_robin over what the target resolves to.
std::shared_ptr<grpc::Channel> channel(const std::string& target, int connection,
                                       const client::TlsCredentials& tls) {
  client::ChannelOptions options;
  options.load_balancing = "round_robin";
  options.tag = connection;
  options.tls = tls;
  return client::open_channel(target, options);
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

uint64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
}

}  // namespace

Runner::Runner(const Options& o, const Scenario& sc)
    : o_(o),
      sc_(sc),
      tls_(client::load_credentials(o.tls.ca, o.tls.cert, o.tls.key, o.tls.server_name,
                                    o.tls.token_file)) {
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
    for (const std::string& t : targets)
      stubs_.push_back(v1::Voxelizer::NewStub(channel(t, c, tls_)));
  for (const Kind& k : sc.kinds) total_weight_ += k.weight;
  stats_.resize(sc.kinds.size());
}

void Runner::upload() {
  for (const std::string& server : o_.servers) {
    auto stub = v1::Voxelizer::NewStub(channel(server, -1, tls_));
    for (const MeshSpec& m : sc_.meshes) {
      std::string id;
      const grpc::Status s = client::upload_scene(*stub, m.bytes, 60, &id);
      if (!s.ok())
        throw Error(StatusCode::kInternal, "--server " + server + ": uploading mesh '" + m.name +
                                               "' failed: " + client::explain_transport(s, tls_));
      if (id != m.id)
        throw Error(StatusCode::kInternal, "--server " + server + ": unexpected scene id");
    }
  }
}

void Runner::phase(bool record, int64_t total, double seconds) {
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(seconds > 0 ? seconds : 1e9));
  std::atomic<int64_t> next{0};
  std::atomic<bool> stop{false};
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

v1::VoxelizeRequest Runner::request_for(const Kind& kind, bool invalid) const {
  v1::VoxelizeRequest req;
  req.set_scene_id(sc_.meshes[kind.mesh_index].id);
  req.set_target(kind.target);
  v1::GridRequest* g = req.mutable_grid();
  g->set_resolution(invalid ? 0 : kind.resolution);  // 0: INVALID_ARGUMENT, by design
  if (kind.has_region) {
    VoxelRegion r;
    r.lo = {kind.region[0], kind.region[1], kind.region[2]};
    r.hi = {kind.region[3], kind.region[4], kind.region[5]};
    *g->mutable_region() = wire::region_to_proto(r);
  }
  if (kind.chunk_bytes) req.mutable_options()->set_max_chunk_bytes(kind.chunk_bytes);
  return req;
}

// A replica the upload did not reach (a name that resolves to several, e.g. a headless Service):
// uploads through this channel and calls again; the latency includes both.
void Runner::again_after_upload(v1::Voxelizer::Stub& stub, const Kind& kind,
                                const v1::VoxelizeRequest& request,
                                const grpc::ClientContext& first, Clock::time_point intended,
                                CallOutcome* out) {
  ++reuploads_;
  // A failed upload is not counted itself: the call below fails and is counted with its status.
  client::upload_scene(stub, sc_.meshes[kind.mesh_index].bytes, 60, nullptr);
  grpc::ClientContext again;
  again.set_deadline(first.deadline());
  auto reader = stub.Voxelize(&again, request);
  v1::VoxelizeResponse msg;
  while (reader->Read(&msg)) {
    out->bytes += msg.ByteSizeLong();
    if (msg.has_chunk()) {
      if (out->chunks == 0) out->ttfc = int64_t(ns_between(intended, Clock::now()));
      ++out->chunks;
    }
  }
  out->status = reader->Finish();
}

void Runner::one_call(std::mt19937_64& rng, Clock::time_point intended, int64_t i, Stats* kinds,
                      bool record) {
  std::uniform_real_distribution<double> u(0, 1);
  double pick = u(rng) * total_weight_;
  size_t k = 0;
  while (k + 1 < sc_.kinds.size() && pick >= sc_.kinds[k].weight) pick -= sc_.kinds[k++].weight;
  const Kind& kind = sc_.kinds[k];
  const double mode = u(rng);
  const bool invalid = mode < sc_.invalid, cancel = !invalid && mode < sc_.invalid + sc_.cancel,
             slow = !invalid && !cancel && mode < sc_.invalid + sc_.cancel + sc_.slow;
  const int cancel_after = int(rng() % 3);  // messages received before the cancel

  const v1::VoxelizeRequest req = request_for(kind, invalid);
  grpc::ClientContext ctx;
  client::set_deadline(ctx, o_.timeout);
  auto& stub = *stubs_[size_t(i) % stubs_.size()];
  auto reader = stub.Voxelize(&ctx, req);
  if (cancel && cancel_after == 0) ctx.TryCancel();
  CallOutcome call;
  v1::VoxelizeResponse msg;
  int messages = 0;
  Clock::time_point last{};
  while (true) {
    if (slow) std::this_thread::sleep_for(std::chrono::milliseconds(sc_.slow_ms));
    if (!reader->Read(&msg)) break;
    const auto t = Clock::now();
    ++messages;
    call.bytes += msg.ByteSizeLong();
    call.header = call.header || msg.has_header();
    if (msg.has_chunk()) {
      if (call.chunks == 0)
        call.ttfc = int64_t(ns_between(intended, t));
      else
        call.gaps.push_back(ns_between(last, t));
      last = t;
      ++call.chunks;
    }
    if (cancel && messages == cancel_after) ctx.TryCancel();
  }
  call.status = reader->Finish();
  if (call.status.error_code() == grpc::StatusCode::NOT_FOUND && !call.header && !invalid)
    again_after_upload(stub, kind, req, ctx, intended, &call);
  const uint64_t ns = ns_between(intended, Clock::now());
  if (!record) return;
  Stats& st = kinds[k];
  ++st.count;
  st.latency.record(ns);
  if (call.ttfc >= 0) st.ttfc.record(uint64_t(call.ttfc));
  for (uint64_t gp : call.gaps) st.gap.record(gp);
  st.chunks += call.chunks;
  st.bytes += call.bytes;
  st.invalid += invalid;
  st.cancelled += cancel;
  st.slow += slow;
  const grpc::StatusCode code = call.status.error_code();
  ++st.codes[wire::grpc_code_go_name(code)];
  if (!call.status.ok()) {
    std::string m = std::string(wire::grpc_code_go_name(code)) + ": " + call.status.error_message();
    if (m.size() > 160) m.resize(160);
    ++st.errors[m];
  }
}

}  // namespace topovox::load
