// The Voxelizer service as its calls share it: the configuration, the scene cache, the job slots,
// the worker threads that drain and shutdown wait for, the job records and the request log. Each
// call is a reactor of its own (streaming_call.h, upload_call.cpp) on raw bytes: requests are
// parsed by the calls' own gate on their worker threads, under a job slot and the memory budget,
// so that malformed bytes are INVALID_ARGUMENT and parsing is bounded like the rest of a job.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <new>
#include <thread>
#include <unordered_map>
#include <utility>

#include "job_slots.h"
#include "request_log.h"
#include "scene_cache.h"
#include "texture_decoder.h"
#include "tokens.h"
#include "topovox/service/server.h"
#include "topovox/status.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/voxelize.h"
#include "topovox/wire/scene.h"
#include "upload_watch.h"

namespace topovox::service {

using Clock = std::chrono::steady_clock;

inline double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

inline Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// The server's limits on converting a scene message (inline or uploaded) while the caller holds
// `held_bytes` of the request; `cancel` stops the conversion.
inline wire::SceneLimits scene_limits(const ServerConfig& cfg, uint64_t held_bytes,
                                      const CancelToken* cancel) {
  wire::SceneLimits limits;
  limits.max_primitives = cfg.max_triangles;
  limits.memory_budget = cfg.memory_budget;
  limits.held_bytes = held_bytes;
  limits.cancel = cancel;
  limits.textures = &texture_decoder();
  return limits;
}

// A call's deadline: the client's, or the server's maximum job time after arrival if earlier.
Clock::time_point job_deadline(const grpc::CallbackServerContext& context,
                               Clock::time_point arrived, double max_job_seconds);

// Runs `f` and turns whatever it throws into a Status.
template <class F>
Status guarded(F&& f) {
  try {
    return f();
  } catch (const Error& e) {
    return e.status();
  } catch (const std::bad_alloc&) {
    return {StatusCode::kResourceExhausted, "out of memory"};
  } catch (const std::exception& e) {
    return {StatusCode::kInternal, e.what()};
  }
}

// A call refused before anything was done for it: finished at once with `status`.
template <class Reactor>
class RefusedCall final : public Reactor {
 public:
  explicit RefusedCall(const grpc::Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

// Every method of topovox.v1.Voxelizer as a callback method on raw bytes.
using RawVoxelizerService =
    v1::Voxelizer::WithRawCallbackMethod_Voxelize<v1::Voxelizer::WithRawCallbackMethod_UploadScene<
        v1::Voxelizer::WithRawCallbackMethod_ListTargets<
            v1::Voxelizer::WithRawCallbackMethod_Rasterize<v1::Voxelizer::Service>>>>;

class VoxelizerService final : public RawVoxelizerService {
 public:
  explicit VoxelizerService(const ServerConfig& config);
  ~VoxelizerService() override { wait_workers(Clock::time_point::max()); }

  // Each returns a new call reactor (voxelize_call.cpp, upload_call.cpp, rasterize_call.cpp).
  grpc::ServerWriteReactor<grpc::ByteBuffer>* Voxelize(grpc::CallbackServerContext* context,
                                                       const grpc::ByteBuffer* request) override;
  grpc::ServerReadReactor<grpc::ByteBuffer>* UploadScene(grpc::CallbackServerContext* context,
                                                         grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListTargets(grpc::CallbackServerContext* context,
                                        const grpc::ByteBuffer* request,
                                        grpc::ByteBuffer* response) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* Rasterize(grpc::CallbackServerContext* context,
                                                        const grpc::ByteBuffer* request) override;

  void start_draining() { draining_.store(true); }
  bool draining() const { return draining_.load(); }
  // Stops every running job (its token cancelled, a stream blocked on its client woken) and
  // refuses queued ones (server shutdown).
  void cancel_all();
  // Waits until every worker thread has finished; false at `until`.
  bool wait_workers(Clock::time_point until);
  ServiceStats stats() const;
  // SIGHUP (Server::reload_tokens): counted in the stats.
  TokenReload reload_tokens();

  // --- used by the calls ---
  const ServerConfig& config() const { return config_; }
  SceneCache& cache() { return cache_; }
  JobSlots& slots() { return slots_; }
  Logger& log() { return log_; }
  uint64_t next_id() { return ++next_id_; }
  UploadWatch& uploads() { return uploads_; }
  void count_refused() { ++refused_; }
  void count_started() { ++started_; }
  void count_permission_denied() { ++permission_denied_; }
  void count_token_limited() { ++token_limited_; }
  // The token gate, the first thing every Voxelizer call does: OK and *caller, or the refusal
  // (UNAUTHENTICATED, counted and logged under `rpc`) that the call finishes with at once.
  grpc::Status authenticate(const grpc::CallbackServerContext& context, const char* rpc,
                            Caller* caller);
  // The cache key of scene `id` for `caller`: the id itself when scenes are shared (or without
  // tokens), else scoped by the token's name, so that another token's lookup misses exactly as
  // for an id nobody uploaded.
  std::string scene_key(const Caller& caller, const std::string& id) const;
  // Admission of a job (or an upload's parse) on the reactor: OK, or UNAVAILABLE while draining,
  // or RESOURCE_EXHAUSTED when max_jobs run and max_queued wait (counted as refused).
  grpc::Status enqueue();
  // On the worker after enqueue(): waits for a slot until `deadline` or the queue wait after
  // `arrived`, whichever is first; RESOURCE_EXHAUSTED (counted as refused) when none came.
  grpc::Status acquire_slot(Clock::time_point arrived, Clock::time_point deadline);
  // Bytes buffered by all uploads in progress, bounded by the scene cache's size (every upload
  // ends in the cache, so buffering more at once cannot succeed). False: over the bound.
  bool reserve_upload(uint64_t bytes);
  void release_upload(uint64_t bytes) { upload_bytes_ -= bytes; }

  // Runs `f` on a new worker thread that drain and shutdown wait for.
  template <class F>
  void spawn(F&& f) {
    {
      std::lock_guard lock(workers_mutex_);
      ++workers_;
    }
    std::thread([this, f = std::forward<F>(f)]() mutable {
      f();
      std::lock_guard lock(workers_mutex_);
      if (--workers_ == 0) workers_cv_.notify_all();
    }).detach();
  }

  // Stoppable work (cancel_all calls `stop`, under a lock that unregister takes, so `stop` never
  // runs after unregister returns). `stop` must not take a lock that is held while calling
  // update_job.
  void register_stop(uint64_t id, std::function<void()> stop);
  void unregister_stop(uint64_t id);
  // Job records: a running job's, updated by its worker (a job is also registered to stop, under
  // the same lock; unregister_stop ends that).
  void register_job(uint64_t id, std::function<void()> stop);
  template <class F>
  void update_job(uint64_t id, F&& f) {
    std::lock_guard lock(jobs_mutex_);
    for (auto it = records_.rbegin(); it != records_.rend(); ++it)
      if (it->id == id) {
        f(*it);
        return;
      }
  }

 private:
  ServerConfig config_;
  SceneCache cache_;
  JobSlots slots_;
  Logger log_;
  std::atomic<bool> draining_{false};
  std::atomic<uint64_t> token_reloads_{0}, token_reloads_refused_{0};
  std::atomic<uint64_t> next_id_{0}, started_{0}, refused_{0}, upload_bytes_{0};
  std::atomic<uint64_t> unauthenticated_{0}, permission_denied_{0}, token_limited_{0};
  TokenGate tokens_;

  std::mutex workers_mutex_;
  std::condition_variable workers_cv_;
  int workers_ = 0;

  mutable std::mutex jobs_mutex_;
  std::deque<JobRecord> records_;
  std::unordered_map<uint64_t, std::function<void()>> stops_;
  UploadWatch uploads_;
};

}  // namespace topovox::service
