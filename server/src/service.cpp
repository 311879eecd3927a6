// The Voxelizer service's shared state (see service.h) and its one unary call, ListTargets.
#include "service.h"

#include "topovox/targets.h"

namespace topovox::service {

VoxelizerService::VoxelizerService(const ServerConfig& config)
    : config_(config),
      cache_(config.cache_bytes),
      slots_(config.max_jobs, config.max_queued),
      log_(config.log) {}

void VoxelizerService::cancel_all() {
  slots_.stop();
  std::lock_guard lock(jobs_mutex_);
  for (auto& [id, token] : live_tokens_) token->cancel();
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
  std::lock_guard lock(jobs_mutex_);
  s.recent.assign(records_.begin(), records_.end());
  return s;
}

bool VoxelizerService::reserve_upload(uint64_t bytes) {
  uint64_t now = upload_bytes_.load();
  do {
    if (now + bytes > config_.cache_bytes) return false;
  } while (!upload_bytes_.compare_exchange_weak(now, now + bytes));
  return true;
}

void VoxelizerService::register_job(uint64_t id, CancelToken* token) {
  std::lock_guard lock(jobs_mutex_);
  live_tokens_[id] = token;
  JobRecord r;
  r.id = id;
  r.running = true;
  r.started = Clock::now();
  records_.push_back(r);
  while (records_.size() > 256) records_.pop_front();
}

void VoxelizerService::unregister_job(uint64_t id) {
  std::lock_guard lock(jobs_mutex_);
  live_tokens_.erase(id);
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

}  // namespace topovox::service
