// The load report: ghz-like field names (count, total, average, latencyDistribution, ...) plus
// the streaming figures (time to first chunk, gaps between chunks, chunks and bytes per second).
#include "report.h"

#include <algorithm>
#include <cstdio>

namespace topovox::load {

namespace {

using json = nlohmann::json;

json distribution(const Histogram& h) {
  json d = json::array();
  for (double p : {50.0, 90.0, 99.0, 99.9, 100.0})
    d.push_back({{"percentage", p}, {"latency", h.percentile(p)}});
  return d;
}

json summary(const Stats& s, double elapsed) {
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

}  // namespace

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

void Stats::merge(const Stats& o) {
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

json make_report(const Options& o, const Scenario& scenario, const std::vector<Stats>& per_kind,
                 const RunFacts& facts) {
  Stats all;
  for (const Stats& s : per_kind) all.merge(s);
  json r = summary(all, facts.elapsed);
  r["date"] = facts.date;
  r["options"] = {{"servers", o.servers},
                  {"concurrency", o.concurrency},
                  {"connections", o.connections},
                  {"rps", o.rps},
                  {"total", o.total},
                  {"duration", o.duration},
                  {"warmup", o.warmup},
                  {"scenario", o.scenario},
                  {"loadBalancing", "round_robin"}};
  r["clientCpuSeconds"] = facts.cpu_seconds;
  r["reuploads"] = facts.reuploads;
  r["clientCpuPercent"] = 100.0 * facts.cpu_seconds / std::max(1e-9, facts.elapsed);
  json per = json::object();
  for (size_t k = 0; k < scenario.kinds.size(); ++k)
    per[scenario.kinds[k].name] = summary(per_kind[k], facts.elapsed);
  r["scenarios"] = per;
  return r;
}

}  // namespace topovox::load
