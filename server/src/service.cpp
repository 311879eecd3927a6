// The Voxelizer service: admission, the scene cache, one worker thread per job streaming tiles
// with one write in flight, drain, and the server that hosts it with health and reflection.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <list>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "topovox/service/server.h"
#include "topovox/targets.h"
#include "topovox/wire/chunks.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/job.h"
#include "topovox/wire/raster.h"
#include "topovox/wire/scene.h"

namespace topovox::service {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

using wire::grpc_code_name;
using wire::to_grpc;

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

// Validated scenes by content hash, least recently used evicted first, bounded in bytes.
class SceneCache {
 public:
  explicit SceneCache(uint64_t capacity) : capacity_(capacity) {}

  std::shared_ptr<const wire::SceneData> get(const std::string& id) {
    std::lock_guard lock(mutex_);
    auto it = index_.find(id);
    if (it == index_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second);
    return it->second->second;
  }
  // False when the scene alone is larger than the cache.
  bool put(const std::string& id, std::shared_ptr<const wire::SceneData> scene) {
    std::lock_guard lock(mutex_);
    if (scene->bytes > capacity_) return false;
    if (auto it = index_.find(id); it != index_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second);
      return true;
    }
    bytes_ += scene->bytes;
    lru_.emplace_front(id, std::move(scene));
    index_[id] = lru_.begin();
    while (bytes_ > capacity_) {
      bytes_ -= lru_.back().second->bytes;
      index_.erase(lru_.back().first);
      lru_.pop_back();
    }
    return true;
  }
  std::pair<uint64_t, uint64_t> usage() const {
    std::lock_guard lock(mutex_);
    return {lru_.size(), bytes_};
  }

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const wire::SceneData>>;
  mutable std::mutex mutex_;
  uint64_t capacity_;
  uint64_t bytes_ = 0;
  std::list<Entry> lru_;
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

// Bounded concurrency with a bounded queue and a bounded wait.
class JobSlots {
 public:
  JobSlots(int max_running, int max_queued) : max_running_(max_running), max_queued_(max_queued) {}
  // Called on the reactor: never blocks. False when running + queued is at its limit.
  bool try_enqueue() {
    std::lock_guard lock(mutex_);
    if (queued_ >= max_queued_ && running_ >= max_running_) return false;
    if (queued_ + running_ >= max_running_ + max_queued_) return false;
    ++queued_;
    return true;
  }
  // On the worker: waits for a slot until `until`; false on timeout or shutdown.
  bool acquire(Clock::time_point until) {
    std::unique_lock lock(mutex_);
    const bool ok = cv_.wait_until(lock, until, [&] { return running_ < max_running_ || stop_; });
    --queued_;
    if (!ok || stop_) return false;
    ++running_;
    return true;
  }
  void release() {
    {
      std::lock_guard lock(mutex_);
      --running_;
    }
    cv_.notify_all();
  }
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
  }
  std::pair<int, int> usage() const {
    std::lock_guard lock(mutex_);
    return {running_, queued_};
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int max_running_, max_queued_;
  int running_ = 0, queued_ = 0;
  bool stop_ = false;
};

class Logger {
 public:
  explicit Logger(bool enabled) : enabled_(enabled) {}
  void line(const std::string& text) {
    if (!enabled_) return;
    std::lock_guard lock(mutex_);
    std::fprintf(stderr, "topovox-server: %s\n", text.c_str());
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::mutex mutex_;
};

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c == '\n') ? ' ' : c;
  }
  return out + "\"";
}

}  // namespace

class VoxelizerService final : public v1::Voxelizer::CallbackService {
 public:
  explicit VoxelizerService(const ServerConfig& config)
      : config_(config),
        cache_(config.cache_bytes),
        slots_(config.max_jobs, config.max_queued),
        log_(config.log) {}

  ~VoxelizerService() override { wait_workers(Clock::time_point::max()); }

  grpc::ServerWriteReactor<v1::VoxelizeResponse>* Voxelize(
      grpc::CallbackServerContext* context, const v1::VoxelizeRequest* request) override;
  grpc::ServerReadReactor<v1::UploadSceneRequest>* UploadScene(
      grpc::CallbackServerContext* context, v1::UploadSceneResponse* response) override;
  grpc::ServerUnaryReactor* ListTargets(grpc::CallbackServerContext* context,
                                        const v1::ListTargetsRequest* request,
                                        v1::ListTargetsResponse* response) override;
  grpc::ServerWriteReactor<v1::RasterizeResponse>* Rasterize(
      grpc::CallbackServerContext* context, const v1::RasterizeRequest* request) override;

  void start_draining() { draining_.store(true); }
  bool draining() const { return draining_.load(); }
  // Cancels every running job and refuses queued ones (server shutdown).
  void cancel_all() {
    slots_.stop();
    std::lock_guard lock(jobs_mutex_);
    for (auto& [id, token] : live_tokens_) token->cancel();
  }
  // Waits until every worker thread has finished; false at `until`.
  bool wait_workers(Clock::time_point until) {
    std::unique_lock lock(workers_mutex_);
    return workers_cv_.wait_until(lock, until, [&] { return workers_ == 0; });
  }

  ServiceStats stats() const {
    ServiceStats s;
    std::tie(s.running_jobs, s.queued_jobs) = slots_.usage();
    std::tie(s.cached_scenes, s.cached_bytes) = cache_.usage();
    s.started_jobs = started_.load();
    s.refused_jobs = refused_.load();
    std::lock_guard lock(jobs_mutex_);
    s.recent.assign(records_.begin(), records_.end());
    return s;
  }

  // --- used by the calls ---
  const ServerConfig& config() const { return config_; }
  SceneCache& cache() { return cache_; }
  JobSlots& slots() { return slots_; }
  Logger& log() { return log_; }
  uint64_t next_id() { return ++next_id_; }
  void count_refused() { ++refused_; }
  void count_started() { ++started_; }
  // Bytes buffered by all uploads in progress, bounded by the scene cache's size (every upload
  // ends in the cache, so buffering more at once cannot succeed). False: over the bound.
  bool reserve_upload(uint64_t bytes) {
    uint64_t now = upload_bytes_.load();
    do {
      if (now + bytes > config_.cache_bytes) return false;
    } while (!upload_bytes_.compare_exchange_weak(now, now + bytes));
    return true;
  }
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

  // Job records: updated under the lock by the job's worker.
  void register_job(uint64_t id, CancelToken* token) {
    std::lock_guard lock(jobs_mutex_);
    live_tokens_[id] = token;
    JobRecord r;
    r.id = id;
    r.running = true;
    r.started = Clock::now();
    records_.push_back(r);
    while (records_.size() > 256) records_.pop_front();
  }
  template <class F>
  void update_job(uint64_t id, F&& f) {
    std::lock_guard lock(jobs_mutex_);
    for (auto it = records_.rbegin(); it != records_.rend(); ++it)
      if (it->id == id) {
        f(*it);
        return;
      }
  }
  void unregister_job(uint64_t id) {
    std::lock_guard lock(jobs_mutex_);
    live_tokens_.erase(id);
  }

 private:
  ServerConfig config_;
  SceneCache cache_;
  JobSlots slots_;
  Logger log_;
  std::atomic<bool> draining_{false};
  std::atomic<uint64_t> next_id_{0}, started_{0}, refused_{0}, upload_bytes_{0};

  std::mutex workers_mutex_;
  std::condition_variable workers_cv_;
  int workers_ = 0;

  mutable std::mutex jobs_mutex_;
  std::deque<JobRecord> records_;
  std::unordered_map<uint64_t, CancelToken*> live_tokens_;
};

namespace {

// A job's deadline: the client's, or the server's maximum job time after arrival if earlier.
Clock::time_point job_deadline(const grpc::CallbackServerContext& context,
                               Clock::time_point arrived, double max_job_seconds) {
  const auto client = context.deadline();
  const auto sys_now = std::chrono::system_clock::now();
  Clock::time_point d = arrived + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(max_job_seconds));
  if (client < sys_now + std::chrono::hours(24 * 365))
    d = std::min(d, arrived + std::chrono::duration_cast<Clock::duration>(client - sys_now));
  return d;
}

// The refusal of a job over the max_jobs / max_queued limits.
std::string jobs_full_message(const ServerConfig& c) {
  return "max_jobs: " + std::to_string(c.max_jobs) + " jobs running and " +
         std::to_string(c.max_queued) + " queued; retry later";
}

// --- Voxelize -----------------------------------------------------------------------------------

// One Voxelize call. The reactor only flips flags; the job's worker thread does everything else
// and is the only one to start writes and to Finish.
class VoxelizeCall final : public grpc::ServerWriteReactor<v1::VoxelizeResponse> {
 public:
  VoxelizeCall(VoxelizerService* service, grpc::CallbackServerContext* context,
               const v1::VoxelizeRequest* request)
      : service_(service), context_(context), request_(request), arrived_(Clock::now()) {
    id_ = service_->next_id();
    if (service_->draining()) {
      log_refusal("UNAVAILABLE", "the server is draining");
      Finish({grpc::StatusCode::UNAVAILABLE, "the server is draining (shutting down)"});
      return;
    }
    if (!service_->slots().try_enqueue()) {
      service_->count_refused();
      const std::string msg = jobs_full_message(service_->config());
      log_refusal("RESOURCE_EXHAUSTED", msg);
      Finish({grpc::StatusCode::RESOURCE_EXHAUSTED, msg});
      return;
    }
    deadline_ = job_deadline(*context_, arrived_, service_->config().max_job_seconds);
    token_.set_deadline(deadline_);
    service_->spawn([this] { run(); });
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard lock(mutex_);
      in_flight_ = false;
      buffered_ -= in_flight_bytes_;
      in_flight_bytes_ = 0;
      if (!ok) stop_locked();
    }
    cv_.notify_all();
  }
  void OnCancel() override {
    {
      std::lock_guard lock(mutex_);
      stop_locked();
    }
    cv_.notify_all();
  }
  void OnDone() override { delete this; }

 private:
  void stop_locked() {
    if (!broken_) {
      broken_ = true;
      stop_asked_ = Clock::now();
      token_.cancel();
    }
  }

  void log_refusal(const char* status, const std::string& msg) {
    service_->log().line("rpc=Voxelize id=" + std::to_string(id_) +
                         " request_id=" + quoted(request_->request_id()) + " status=" + status +
                         " msg=" + quoted(msg));
  }

  // Writes one message, waiting first for the previous write to complete (backpressure).
  void write(v1::VoxelizeResponse&& message, size_t held_bytes = 0) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_until(lock, deadline_, [&] { return !in_flight_ || broken_; })) {
      lock.unlock();
      throw Error(StatusCode::kDeadlineExceeded,
                  "the job's deadline passed while the client "
                  "was not reading");
    }
    if (broken_) throw Error(StatusCode::kCancelled, "the client cancelled or went away");
    current_ = std::move(message);
    in_flight_ = true;
    in_flight_bytes_ = current_.ByteSizeLong();
    buffered_ += in_flight_bytes_;
    peak_buffered_ = std::max(peak_buffered_, buffered_ + held_bytes);
    if (current_.has_chunk()) {
      ++chunks_;
      bytes_written_ +=
          current_.chunk().masks().size() + 4 * size_t(current_.chunk().brick_coords_size());
    }
    lock.unlock();
    StartWrite(&current_);
  }

  // The engine's sink: each finished tile becomes chunks, written one at a time.
  class StreamingSink final : public VoxelSink {
   public:
    StreamingSink(VoxelizeCall& call, const wire::JobSpec& job, size_t chunk_bytes)
        : call_(call), job_(job), chunk_bytes_(chunk_bytes) {}
    void consume(TileBricks&& tile) override {
      const size_t held = tile.bricks.size() * sizeof(Brick);
      wire::encode_tile(tile, chunk_bytes_, [&](v1::BrickChunk&& chunk) {
        v1::VoxelizeResponse r;
        *r.mutable_chunk() = std::move(chunk);
        call_.write(std::move(r), held);
        call_.publish_progress();
      });
    }
    bool keeps_bricks() const override { return false; }

   private:
    VoxelizeCall& call_;
    const wire::JobSpec& job_;
    size_t chunk_bytes_;
  };

  void publish_progress() {
    std::lock_guard lock(mutex_);
    const uint64_t id = id_;
    const uint64_t chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
    service_->update_job(id, [&](JobRecord& r) {
      r.chunks = chunks;
      r.bytes_written = bytes;
      r.peak_buffered_bytes = peak;
    });
  }

  void run() {
    if (!service_->slots().acquire(std::min(
            deadline_,
            arrived_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                           service_->config().queue_wait_seconds))))) {
      service_->count_refused();
      const Status s{StatusCode::kResourceExhausted,
                     "max_jobs: no job slot became free within " +
                         std::to_string(service_->config().queue_wait_seconds) + " s (" +
                         std::to_string(service_->config().max_jobs) +
                         " jobs running); retry later"};
      finish(s);
      return;
    }
    admitted_ = Clock::now();
    service_->count_started();
    service_->register_job(id_, &token_);
    const Status status = guarded([&] { return execute(); });
    engine_stopped_ = Clock::now();
    service_->slots().release();
    {
      std::lock_guard lock(mutex_);
      const auto stop = stop_asked_;
      const uint64_t chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
      const auto stopped = engine_stopped_;
      const std::string code = grpc_code_name(to_grpc(status).error_code());
      service_->update_job(id_, [&](JobRecord& r) {
        r.running = false;
        r.status = code;
        r.stop_asked = stop;
        r.engine_stopped = stopped;
        r.chunks = chunks;
        r.bytes_written = bytes;
        r.peak_buffered_bytes = peak;
      });
    }
    service_->unregister_job(id_);
    finish(status);
  }

  Status execute() {
    const ServerConfig& cfg = service_->config();
    std::shared_ptr<const wire::SceneData> scene;
    std::string scene_name = "inline";
    if (request_->has_scene()) {
      auto data = std::make_shared<wire::SceneData>();
      if (Status s = wire::scene_from_proto(request_->scene(), cfg.max_triangles, data.get());
          !s.ok())
        return s;
      scene = std::move(data);
    } else if (request_->scene_source_case() == v1::VoxelizeRequest::kSceneId) {
      scene_name = scene_name_ = request_->scene_id();
      scene = service_->cache().get(request_->scene_id());
      if (!scene)
        return {StatusCode::kNotFound, "scene_id: '" + request_->scene_id() +
                                           "' is not in the scene cache (upload it again)"};
    } else {
      return {StatusCode::kInvalidArgument, "scene: give scene or scene_id"};
    }
    primitives_ = scene->primitives;
    scene_name_ = scene_name;
    wire::RequestLimits limits;
    limits.max_grid_dim = cfg.max_grid_dim;
    limits.max_bricks = cfg.max_bricks;
    limits.memory_budget = cfg.memory_budget;
    limits.engine_threads = cfg.engine_threads;
    wire::JobSpec job;
    if (Status s =
            wire::job_from_proto(*request_, topovox::scene_bounds(scene->scene), limits, &job);
        !s.ok())
      return s;
    grid_ = job.grid;
    target_ = std::string(target_info(job.options.target).name);
    job.options.cancel = &token_;
    token_.check();  // a request that expired in the queue does no work

    v1::VoxelizeResponse head;
    v1::VoxelizeHeader* h = head.mutable_header();
    *h->mutable_grid() = wire::grid_to_proto(job.grid);
    h->set_brick_size(kBrickSize);
    h->set_tile_size(job.options.tile_size);
    h->set_target(target_);
    *h->mutable_region() = wire::region_to_proto(job.region);
    if (scene_name != "inline") h->set_scene_id(scene_name);
    write(std::move(head));

    auto last_progress = Clock::now();
    job.options.progress = [&](double f) {
      const auto now = Clock::now();
      if (f < 1.0 && now - last_progress < std::chrono::milliseconds(100)) return;
      last_progress = now;
      v1::VoxelizeResponse p;
      p.mutable_progress()->set_fraction(f);
      write(std::move(p));
    };
    const size_t chunk_bytes =
        job.max_chunk_bytes == 0
            ? cfg.default_chunk_bytes
            : std::clamp<size_t>(job.max_chunk_bytes, wire::kBrickWireBytes, cfg.max_chunk_bytes);
    StreamingSink sink(*this, job, chunk_bytes);
    const auto t_engine = Clock::now();
    const VoxelizeStats stats = voxelize(scene->scene, job.grid, job.options, sink);
    engine_stopped_ = Clock::now();

    v1::VoxelizeResponse sum;
    v1::Summary* s = sum.mutable_summary();
    // With a region the counts are those of the clipped bricks actually sent.
    voxels_ = stats.voxels;
    bricks_ = stats.bricks;
    s->set_voxels(stats.voxels);
    s->set_bricks(stats.bricks);
    s->set_tiles(stats.tiles);
    s->set_engine_used(engine_name(stats.engine_used));
    s->set_dimensions(stats.dimensions);
    s->set_queue_seconds(seconds_between(arrived_, admitted_));
    s->set_setup_seconds(seconds_between(admitted_, t_engine) + stats.setup_seconds);
    s->set_engine_seconds(seconds_between(t_engine, engine_stopped_));
    s->set_total_seconds(seconds_between(arrived_, Clock::now()));
    {
      std::lock_guard lock(mutex_);
      s->set_chunks(chunks_);
    }
    write(std::move(sum));
    return Status::Ok();
  }

  // Waits for the last write (OnWriteDone comes even when the call is cancelled), then finishes.
  void finish(const Status& status) {
    {
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !in_flight_; });
    }
    const grpc::Status g = to_grpc(status);
    const double ms = 1e3 * seconds_between(arrived_, Clock::now());
    char grid[96] = "-";
    if (grid_.dims[0] > 0)
      std::snprintf(grid, sizeof grid, "%lldx%lldx%lld", static_cast<long long>(grid_.dims[0]),
                    static_cast<long long>(grid_.dims[1]), static_cast<long long>(grid_.dims[2]));
    uint64_t chunks;
    {
      std::lock_guard lock(mutex_);
      chunks = chunks_;
    }
    service_->log().line(
        "rpc=Voxelize id=" + std::to_string(id_) + " request_id=" + quoted(request_->request_id()) +
        " scene=" + scene_name_ + " primitives=" + std::to_string(primitives_) + " grid=" + grid +
        " target=" + (target_.empty() ? "-" : target_) + " voxels=" + std::to_string(voxels_) +
        " bricks=" + std::to_string(bricks_) + " chunks=" + std::to_string(chunks) +
        " ms=" + std::to_string(int64_t(ms)) + " status=" + grpc_code_name(g.error_code()) +
        (g.ok() ? "" : " msg=" + quoted(g.error_message())));
    Finish(g);  // the reactor may be deleted from here on
  }

  VoxelizerService* service_;
  grpc::CallbackServerContext* context_;
  const v1::VoxelizeRequest* request_;
  uint64_t id_ = 0;
  Clock::time_point arrived_, admitted_, deadline_, engine_stopped_;
  CancelToken token_;

  std::mutex mutex_;
  std::condition_variable cv_;
  bool in_flight_ = false;
  bool broken_ = false;
  Clock::time_point stop_asked_{};
  v1::VoxelizeResponse current_;
  size_t in_flight_bytes_ = 0, buffered_ = 0, peak_buffered_ = 0;
  uint64_t chunks_ = 0, bytes_written_ = 0;

  // For the log line (worker thread only).
  std::string scene_name_ = "-", target_;
  uint64_t primitives_ = 0, voxels_ = 0, bricks_ = 0;
  Grid grid_{{}, 1, {0, 0, 0}};
};

// --- UploadScene --------------------------------------------------------------------------------

class UploadCall final : public grpc::ServerReadReactor<v1::UploadSceneRequest> {
 public:
  UploadCall(VoxelizerService* service, v1::UploadSceneResponse* response)
      : service_(service), response_(response), arrived_(Clock::now()) {
    id_ = service_->next_id();
    if (service_->draining()) {
      done({StatusCode::kInternal, ""}, {grpc::StatusCode::UNAVAILABLE, "the server is draining"});
      return;
    }
    StartRead(&part_);
  }
  void OnReadDone(bool ok) override {
    if (ok) {
      const uint64_t part = part_.scene_part().size();
      if (bytes_.size() + part > service_->config().max_scene_bytes) {
        const Status s{StatusCode::kResourceExhausted,
                       "scene_part: the scene exceeds the server's limit of " +
                           std::to_string(service_->config().max_scene_bytes) +
                           " bytes (--max-scene-mib)"};
        done(s, to_grpc(s));
        return;
      }
      if (!service_->reserve_upload(part)) {
        const Status s{StatusCode::kResourceExhausted,
                       "scene_part: the uploads in progress would exceed the server's scene "
                       "cache (--cache-mib); retry later"};
        done(s, to_grpc(s));
        return;
      }
      reserved_ += part;
      bytes_ += part_.scene_part();
      ++parts_;
      StartRead(&part_);
      return;
    }
    // The client finished sending (or went away): parse and validate off the reactor.
    service_->spawn([this] {
      std::string id;
      const Status s = guarded([&]() -> Status {
        v1::Scene scene;
        if (!scene.ParseFromString(bytes_))
          return {StatusCode::kInvalidArgument, "scene_part: the " + std::to_string(bytes_.size()) +
                                                    " bytes received in " + std::to_string(parts_) +
                                                    " parts are not a serialized topovox.v1.Scene"};
        auto data = std::make_shared<wire::SceneData>();
        if (Status v = wire::scene_from_proto(scene, service_->config().max_triangles, data.get());
            !v.ok())
          return v;
        id = wire::content_hash(bytes_);
        if (!service_->cache().put(id, data))
          return {StatusCode::kResourceExhausted,
                  "scene: " + std::to_string(data->bytes) +
                      " bytes of geometry exceed the server's scene cache (--cache-mib)"};
        response_->set_scene_id(id);
        response_->set_triangles(data->primitives);
        response_->set_bytes(bytes_.size());
        return Status::Ok();
      });
      done(s, to_grpc(s));
    });
  }
  void OnDone() override { delete this; }

 private:
  void done(const Status&, const grpc::Status& g) {
    service_->release_upload(reserved_);
    reserved_ = 0;
    service_->log().line("rpc=UploadScene id=" + std::to_string(id_) + " bytes=" +
                         std::to_string(bytes_.size()) + " parts=" + std::to_string(parts_) +
                         " scene=" + (response_->scene_id().empty() ? "-" : response_->scene_id()) +
                         " primitives=" + std::to_string(response_->triangles()) + " ms=" +
                         std::to_string(int64_t(1e3 * seconds_between(arrived_, Clock::now()))) +
                         " status=" + grpc_code_name(g.error_code()) +
                         (g.ok() ? "" : " msg=" + quoted(g.error_message())));
    Finish(g);
  }

  VoxelizerService* service_;
  v1::UploadSceneResponse* response_;
  Clock::time_point arrived_;
  uint64_t id_ = 0;
  v1::UploadSceneRequest part_;
  std::string bytes_;
  uint64_t parts_ = 0;
  uint64_t reserved_ = 0;  // bytes counted in the service's upload bound
};

// --- Rasterize ----------------------------------------------------------------------------------

// One Rasterize call: admitted like a Voxelize job (the same slots), validated, rasterized with
// the call's token (deadline, cancel), then the pixels streamed chunk by chunk with backpressure.
// As with VoxelizeCall, the worker thread starts every write and Finishes.
class RasterizeCall final : public grpc::ServerWriteReactor<v1::RasterizeResponse> {
 public:
  RasterizeCall(VoxelizerService* service, grpc::CallbackServerContext* context,
                const v1::RasterizeRequest* request)
      : service_(service), request_(request), arrived_(Clock::now()) {
    id_ = service_->next_id();
    if (service_->draining()) {
      log({grpc::StatusCode::UNAVAILABLE, "the server is draining"});
      Finish({grpc::StatusCode::UNAVAILABLE, "the server is draining (shutting down)"});
      return;
    }
    if (!service_->slots().try_enqueue()) {
      service_->count_refused();
      finish_now({StatusCode::kResourceExhausted, jobs_full_message(service_->config())});
      return;
    }
    deadline_ = job_deadline(*context, arrived_, service_->config().max_job_seconds);
    token_.set_deadline(deadline_);
    service_->spawn([this] { run(); });
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard lock(mutex_);
      in_flight_ = false;
      if (!ok) stop_locked();
    }
    cv_.notify_all();
  }
  void OnCancel() override {
    {
      std::lock_guard lock(mutex_);
      stop_locked();
    }
    cv_.notify_all();
  }
  void OnDone() override { delete this; }

 private:
  void stop_locked() {
    broken_ = true;
    token_.cancel();
  }

  void finish_now(const Status& s) {
    log(to_grpc(s));
    Finish(to_grpc(s));
  }

  void log(const grpc::Status& g) {
    service_->log().line(
        "rpc=Rasterize id=" + std::to_string(id_) + " request_id=" +
        quoted(request_->request_id()) + " size=" + std::to_string(request_->width()) + "x" +
        std::to_string(request_->height()) + " paths=" + std::to_string(request_->paths_size()) +
        " pixels=" + std::to_string(pixels_) + " chunks=" + std::to_string(chunks_) +
        " ms=" + std::to_string(int64_t(1e3 * seconds_between(arrived_, Clock::now()))) +
        " status=" + grpc_code_name(g.error_code()) +
        (g.ok() ? "" : " msg=" + quoted(g.error_message())));
  }

  // Writes one message after the previous write completed (backpressure).
  void write(v1::RasterizeResponse&& message) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_until(lock, deadline_, [&] { return !in_flight_ || broken_; }))
      throw Error(StatusCode::kDeadlineExceeded,
                  "the job's deadline passed while the client was not reading");
    if (broken_) throw Error(StatusCode::kCancelled, "the client cancelled or went away");
    current_ = std::move(message);
    in_flight_ = true;
    if (current_.has_chunk()) ++chunks_;
    lock.unlock();
    StartWrite(&current_);
  }

  void run() {
    const ServerConfig& cfg = service_->config();
    if (!service_->slots().acquire(std::min(
            deadline_, arrived_ + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(cfg.queue_wait_seconds))))) {
      service_->count_refused();
      finish({StatusCode::kResourceExhausted, "max_jobs: no job slot became free within " +
                                                  std::to_string(cfg.queue_wait_seconds) +
                                                  " s; retry later"});
      return;
    }
    const auto admitted = Clock::now();
    service_->count_started();
    service_->register_job(id_, &token_);
    raster2d::RasterResult result;
    double engine_s = 0;
    Status status = guarded([&]() -> Status {
      wire::RasterLimits limits;
      limits.max_pixels = cfg.max_raster_pixels;
      limits.max_segments = cfg.max_raster_segments;
      limits.threads = cfg.engine_threads;
      wire::RasterJob job;
      if (Status s = wire::raster_from_proto(*request_, limits, &job); !s.ok()) return s;
      job.options.cancel = &token_;
      token_.check();  // a request that expired in the queue does no work
      const auto t0 = Clock::now();
      result = raster2d::rasterize(job.input, job.options);
      engine_s = seconds_between(t0, Clock::now());
      path_index_ = job.options.path_index;
      target_ = std::string(raster2d::target2d_info(job.options.target).name);
      chunk_bytes_ = job.max_chunk_bytes == 0
                         ? cfg.default_chunk_bytes
                         : std::clamp<size_t>(job.max_chunk_bytes, 15, cfg.max_chunk_bytes);
      return Status::Ok();
    });
    // The slot is held while streaming: a slow reader keeps its result and its slot, so the
    // results held at once are bounded by --max-jobs.
    if (status.ok())
      status = guarded([&]() -> Status {
        v1::RasterizeResponse head;
        v1::RasterizeHeader* h = head.mutable_header();
        h->set_width(result.width);
        h->set_height(result.height);
        h->set_target(target_);
        h->set_path_index(path_index_);
        write(std::move(head));
        const size_t per = wire::pixels_per_chunk(chunk_bytes_, path_index_);
        for (size_t at = 0; at < result.pixels.size(); at += per) {
          token_.check();
          const size_t n = std::min(per, result.pixels.size() - at);
          v1::RasterizeResponse r;
          v1::PixelChunk* c = r.mutable_chunk();
          c->mutable_xy()->Reserve(int(2 * n));
          for (size_t i = at; i < at + n; ++i) {
            c->add_xy(result.pixels[i].x);
            c->add_xy(result.pixels[i].y);
          }
          if (path_index_)
            c->mutable_path_index()->Add(result.path_of_pixel.begin() + std::ptrdiff_t(at),
                                         result.path_of_pixel.begin() + std::ptrdiff_t(at + n));
          write(std::move(r));
        }
        pixels_ = result.pixels.size();
        v1::RasterizeResponse sum;
        v1::RasterizeSummary* s = sum.mutable_summary();
        s->set_pixels(result.pixels.size());
        s->set_segments(result.stats.segments);
        s->set_crossings(result.stats.crossings);
        s->set_chunks(chunks_);
        s->set_queue_seconds(seconds_between(arrived_, admitted));
        s->set_engine_seconds(engine_s);
        s->set_total_seconds(seconds_between(arrived_, Clock::now()));
        write(std::move(sum));
        return Status::Ok();
      });
    service_->slots().release();
    service_->update_job(id_, [&](JobRecord& r) {
      r.running = false;
      r.status = grpc_code_name(to_grpc(status).error_code());
      r.chunks = chunks_;
    });
    service_->unregister_job(id_);
    finish(status);
  }

  // Waits for the last write, then finishes (the reactor may be deleted after Finish).
  void finish(const Status& status) {
    {
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !in_flight_; });
    }
    const grpc::Status g = to_grpc(status);
    log(g);
    Finish(g);
  }

  VoxelizerService* service_;
  const v1::RasterizeRequest* request_;
  Clock::time_point arrived_, deadline_;
  uint64_t id_ = 0;
  CancelToken token_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool in_flight_ = false, broken_ = false;
  v1::RasterizeResponse current_;
  bool path_index_ = false;
  std::string target_;
  size_t chunk_bytes_ = 0;
  uint64_t chunks_ = 0, pixels_ = 0;
};

}  // namespace

grpc::ServerWriteReactor<v1::RasterizeResponse>* VoxelizerService::Rasterize(
    grpc::CallbackServerContext* context, const v1::RasterizeRequest* request) {
  return new RasterizeCall(this, context, request);
}

grpc::ServerWriteReactor<v1::VoxelizeResponse>* VoxelizerService::Voxelize(
    grpc::CallbackServerContext* context, const v1::VoxelizeRequest* request) {
  return new VoxelizeCall(this, context, request);
}

grpc::ServerReadReactor<v1::UploadSceneRequest>* VoxelizerService::UploadScene(
    grpc::CallbackServerContext*, v1::UploadSceneResponse* response) {
  return new UploadCall(this, response);
}

grpc::ServerUnaryReactor* VoxelizerService::ListTargets(grpc::CallbackServerContext* context,
                                                        const v1::ListTargetsRequest*,
                                                        v1::ListTargetsResponse* response) {
  for (const TargetInfo& t : target_catalogue()) {
    v1::TargetInfo* out = response->add_targets();
    out->set_name(std::string(t.name));
    out->set_guarantee(std::string(t.guarantee));
    out->set_description(std::string(t.description));
    out->set_separation(t.separation);
    out->set_tunnel_free(t.tunnel_free);
  }
  log_.line("rpc=ListTargets id=" + std::to_string(next_id()) +
            " targets=" + std::to_string(response->targets_size()) + " status=OK");
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

// --- Server -------------------------------------------------------------------------------------

Server::Server(const ServerConfig& config) : config_(config) {
  service_ = std::make_unique<VoxelizerService>(config_);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config_.listen, grpc::InsecureServerCredentials(), &port_);
  builder.SetMaxReceiveMessageSize(int(std::min<uint64_t>(config_.max_message_bytes, INT32_MAX)));
  builder.SetMaxSendMessageSize(int(std::min<uint64_t>(
      uint64_t(config_.max_chunk_bytes) + 4096 + config_.max_chunk_bytes / 8, INT32_MAX)));
  builder.RegisterService(service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port_ == 0)
    throw Error(StatusCode::kInternal, "--listen " + config_.listen + ": cannot listen there");
  server_->GetHealthCheckService()->SetServingStatus(true);
  server_->GetHealthCheckService()->SetServingStatus("topovox.v1.Voxelizer", true);
}

Server::~Server() {
  if (server_) {
    service_->start_draining();
    service_->cancel_all();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
    server_->Wait();
  }
  service_->wait_workers(Clock::time_point::max());
}

ServiceStats Server::stats() const {
  return service_->stats();
}

bool Server::drain() {
  server_->GetHealthCheckService()->SetServingStatus(false);
  service_->start_draining();
  const bool finished = service_->wait_workers(
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(config_.drain_seconds)));
  if (!finished) service_->cancel_all();
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  return finished;
}

void Server::wait() {
  server_->Wait();
}

}  // namespace topovox::service
