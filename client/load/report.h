// topovox-load's measurements and its report: per-call figures gathered per worker and kind,
// merged, and printed as ghz-like JSON (durations in ns) or as text.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "histogram.h"
#include "options.h"
#include "scenario.h"

namespace topovox::load {

// What the calls of one kind measured (one worker's, or merged).
struct Stats {
  Histogram latency, ttfc, gap;  // whole call, time to first chunk, gaps between chunks
  std::map<std::string, uint64_t> codes, errors;
  uint64_t count = 0, chunks = 0, bytes = 0, invalid = 0, cancelled = 0, slow = 0;
  void merge(const Stats& o);
};

// What a measured phase gives the report besides the per-kind stats.
struct RunFacts {
  double elapsed = 0;      // seconds of the measured phase
  double cpu_seconds = 0;  // the client's CPU during it
  uint64_t reuploads = 0;  // uploads through a call's own channel (a replica had no scene)
  std::string date;        // UTC start, ISO 8601
};

// The JSON report: the totals, then per kind (`per_kind` parallel to scenario.kinds).
nlohmann::json make_report(const Options& o, const Scenario& scenario,
                           const std::vector<Stats>& per_kind, const RunFacts& facts);

// The report as text on stdout (what --json leaves out: nothing but the layout).
void print_human(const nlohmann::json& report);

}  // namespace topovox::load
