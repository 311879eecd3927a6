// The Voxelizer service's shared state (see service.h) and its one unary call, ListTargets.
#include "service.h"
#include "tsan_handoff.h"

#include "raw_request.h"
#include "topovox/targets.h"
#include "topovox/wire/grpc_status.h"

namespace topovox::service {

Clock::time_point job_deadline(const grpc::CallbackServerContext& context,
                               Clock::time_point arrived, double max_job_seconds) {
  const auto client = context.deadline();
  const auto sys_now = std::chrono::system_clock::now();
  Clock::time_point d = arrived + seconds(max_job_seconds);
  if (client < sys_now + std::chrono::hours(24 * 365))
    d = std::min(d, arrived + std::chrono::duration_cast<Clock::duration>(client - sys_now));
  return d;
}

VoxelizerService::VoxelizerService(const ServerConfig& config)
    : config_(config),
      cache_(config.cache_bytes),
      slots_(config.max_jobs, config.max_queued),
      log_(config.log),
      tokens_(config.token_file),
      uploads_(config.max_stall_seconds) {
  published_to_grpc(this);
}

void VoxelizerService::cancel_all() {
  slots_.stop();
  std::lock_guard lock(jobs_mutex_);
  for (auto& [id, stop] : stops_) stop();
}

grpc::Status VoxelizerService::enqueue() {
  if (draining()) return {grpc::StatusCode::UNAVAILABLE, "the server is draining (shutting down)"};
  if (slots_.try_enqueue()) return grpc::Status::OK;
  count_refused();
  return {grpc::StatusCode::RESOURCE_EXHAUSTED,
          "max_jobs: " + std::to_string(config_.max_jobs) + " jobs running and " +
              std::to_string(config_.max_queued) + " queued; retry later"};
}

grpc::Status VoxelizerService::acquire_slot(Clock::time_point arrived, Clock::time_point deadline) {
  if (slots_.acquire(std::min(deadline, arrived + seconds(config_.queue_wait_seconds))))
    return grpc::Status::OK;
  count_refused();
  return {grpc::StatusCode::RESOURCE_EXHAUSTED,
          "max_jobs: no job slot became free within " + std::to_string(config_.queue_wait_seconds) +
              " s (" + std::to_string(config_.max_jobs) + " jobs running); retry later"};
}

bool VoxelizerService::wait_workers(Clock::time_point until) {
  std::unique_lock lock(workers_mutex_);
  return workers_cv_.wait_until(lock, until, [&] { return workers_ == 0; });
}

ServiceStats VoxelizerService::stats() const {
  ServiceStats s;
  std::tie(s.running_jobs, s.queued_jobs) = slots_.usage();
  std::tie(s.cached_scenes, s.cached_bytes) = cache_.usage();
  s.started_jobs = started_.load();
  s.refused_jobs = refused_.load();
  s.upload_bytes = upload_bytes_.load();
  s.unauthenticated_calls = unauthenticated_.load();
  s.permission_denied_calls = permission_denied_.load();
  s.token_limited_calls = token_limited_.load();
  s.token_reloads = token_reloads_.load();
  s.token_reloads_refused = token_reloads_refused_.load();
  s.accepted_tokens = tokens_.size();
  std::lock_guard lock(jobs_mutex_);
  s.recent.assign(records_.begin(), records_.end());
  return s;
}

grpc::Status VoxelizerService::authenticate(const grpc::CallbackServerContext& context,
                                            const char* rpc, Caller* caller) {
  const Clock::time_point arrived = Clock::now();
  grpc::Status status = tokens_.check(context, caller);
  if (status.ok()) return status;
  ++unauthenticated_;
  log_.line(request_line(rpc, next_id(), "token=-", arrived, status));
  return status;
}

std::string VoxelizerService::scene_key(const Caller& caller, const std::string& id) const {
  // Names have no newline: the key's first line is the owner, whatever the id holds.
  if (!caller.usage || config_.shared_scenes) return id;
  return caller.name + "\n" + id;
}

TokenReload VoxelizerService::reload_tokens() {
  TokenReload r = tokens_.reload();
  ++(r.ok ? token_reloads_ : token_reloads_refused_);
  return r;
}

bool VoxelizerService::reserve_upload(uint64_t bytes) {
  return add_within(upload_bytes_, bytes, config_.cache_bytes);
}

void VoxelizerService::register_stop(uint64_t id, std::function<void()> stop) {
  std::lock_guard lock(jobs_mutex_);
  stops_[id] = std::move(stop);
}

void VoxelizerService::unregister_stop(uint64_t id) {
  std::lock_guard lock(jobs_mutex_);
  stops_.erase(id);
}

void VoxelizerService::register_job(uint64_t id, std::function<void()> stop) {
  std::lock_guard lock(jobs_mutex_);
  stops_[id] = std::move(stop);
  JobRecord r;
  r.id = id;
  r.running = true;
  r.started = Clock::now();
  records_.push_back(r);
  while (records_.size() > 256) records_.pop_front();
}

grpc::ServerUnaryReactor* VoxelizerService::ListTargets(grpc::CallbackServerContext* context,
                                                        const grpc::ByteBuffer* request,
                                                        grpc::ByteBuffer* response) {
  received_from_grpc(this);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  Caller caller;
  if (grpc::Status refused = authenticate(*context, "ListTargets", &caller); !refused.ok()) {
    reactor->Finish(refused);
    return reactor;
  }
  // The request has no fields: anything but a few bytes of unknown ones is not one.
  constexpr uint64_t kListTargetsBudget = 64 << 10;
  v1::ListTargetsRequest parsed;
  const Status s = RawRequest(request).parse(kListTargetsBudget, &parsed);
  v1::ListTargetsResponse out;
  if (s.ok())
    for (const TargetInfo& t : target_catalogue()) {
      v1::TargetInfo* info = out.add_targets();
      info->set_name(std::string(t.name));
      info->set_guarantee(std::string(t.guarantee));
      info->set_description(std::string(t.description));
      info->set_separation(t.separation);
      info->set_tunnel_free(t.tunnel_free);
    }
  bool own = false;
  if (s.ok())
    (void)grpc::SerializationTraits<v1::ListTargetsResponse>::Serialize(out, response, &own);
  const grpc::Status status = wire::to_grpc(s);
  log_.line(request_line("ListTargets", next_id(),
                         "targets=" + std::to_string(out.targets_size()) + caller.log_field(),
                         Clock::now(), status));
  reactor->Finish(status);
  return reactor;
}

}  // namespace topovox::service
