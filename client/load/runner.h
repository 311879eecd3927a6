// topovox-load's runner: channels to the servers, the upload of every mesh, and phases of calls
// from `concurrency` workers (closed loop, or open loop at a fixed rate), each call measured.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "options.h"
#include "report.h"
#include "scenario.h"
#include "topovox/client/tls.h"
#include "topovox/v1/voxelizer.grpc.pb.h"

namespace topovox::load {

class Runner {
 public:
  using Clock = std::chrono::steady_clock;

  Runner(const Options& o, const Scenario& sc);

  // Uploads every mesh once to every listed server (the scene cache is per replica).
  void upload();
  // One phase: measured (record) or warm-up; ends after `total` calls (if > 0) or at `seconds`.
  void phase(bool record, int64_t total, double seconds);

  const std::vector<Stats>& stats() const { return stats_; }  // per kind, measured phases
  double elapsed() const { return elapsed_; }                 // of the last measured phase
  uint64_t reuploads() const { return reuploads_; }

 private:
  // What one call saw, before it is recorded.
  struct CallOutcome {
    grpc::Status status;
    bool header = false;
    uint64_t chunks = 0, bytes = 0;
    int64_t ttfc = -1;  // ns from the intended start to the first chunk; -1: none
    std::vector<uint64_t> gaps;
  };

  void one_call(std::mt19937_64& rng, Clock::time_point intended, int64_t i, Stats* kinds,
                bool record);
  v1::VoxelizeRequest request_for(const Kind& kind, bool invalid) const;
  void again_after_upload(v1::Voxelizer::Stub& stub, const Kind& kind,
                          const v1::VoxelizeRequest& request, const grpc::ClientContext& first,
                          Clock::time_point intended, CallOutcome* out);

  const Options& o_;
  const Scenario& sc_;
  const client::TlsCredentials tls_;
  std::vector<std::unique_ptr<v1::Voxelizer::Stub>> stubs_;
  double total_weight_ = 0;
  std::vector<Stats> stats_;
  std::atomic<int64_t> done_{0};
  std::atomic<uint64_t> reuploads_{0};
  double elapsed_ = 0;
};

}  // namespace topovox::load
