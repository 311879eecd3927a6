// The streaming calls' shared machinery (see streaming_call.h), instantiated for Voxelize and
// Rasterize.
#include "streaming_call.h"

#include <algorithm>
#include <utility>

#include "topovox/wire/chunks.h"
#include "topovox/wire/grpc_status.h"

namespace topovox::service {

namespace {

// A job's deadline: the client's, or the server's maximum job time after arrival if earlier.
Clock::time_point job_deadline(const grpc::CallbackServerContext& context,
                               Clock::time_point arrived, double max_job_seconds) {
  const auto client = context.deadline();
  const auto sys_now = std::chrono::system_clock::now();
  Clock::time_point d = arrived + seconds(max_job_seconds);
  if (client < sys_now + std::chrono::hours(24 * 365))
    d = std::min(d, arrived + std::chrono::duration_cast<Clock::duration>(client - sys_now));
  return d;
}

// The payload of a chunk message as the job record counts bytes written.
size_t chunk_payload(const v1::VoxelizeResponse& r) {
  return wire::chunk_payload_bytes(r.chunk());
}
size_t chunk_payload(const v1::RasterizeResponse& r) {
  return r.chunk().ByteSizeLong();
}

}  // namespace

template <class Response>
StreamingCall<Response>::StreamingCall(VoxelizerService* service,
                                       grpc::CallbackServerContext* context, const char* rpc,
                                       const std::string& request_id,
                                       std::unique_ptr<StreamingJob<Response>> job)
    : service_(service),
      rpc_(rpc),
      request_id_(request_id),
      job_(std::move(job)),
      arrived_(Clock::now()) {
  id_ = service_->next_id();
  if (service_->draining()) {
    finish({grpc::StatusCode::UNAVAILABLE, "the server is draining (shutting down)"}, "");
    return;
  }
  if (!service_->slots().try_enqueue()) {
    service_->count_refused();
    const ServerConfig& c = service_->config();
    finish({grpc::StatusCode::RESOURCE_EXHAUSTED,
            "max_jobs: " + std::to_string(c.max_jobs) + " jobs running and " +
                std::to_string(c.max_queued) + " queued; retry later"},
           "");
    return;
  }
  deadline_ = job_deadline(*context, arrived_, service_->config().max_job_seconds);
  token_.set_deadline(deadline_);
  service_->spawn([this] { run(); });
}

template <class Response>
void StreamingCall<Response>::OnWriteDone(bool ok) {
  {
    std::lock_guard lock(mutex_);
    in_flight_ = false;
    buffered_ -= in_flight_bytes_;
    in_flight_bytes_ = 0;
    if (!ok) stop_locked();
  }
  cv_.notify_all();
}

template <class Response>
void StreamingCall<Response>::OnCancel() {
  {
    std::lock_guard lock(mutex_);
    stop_locked();
  }
  cv_.notify_all();
}

// The first stop request is recorded (the job record's stop_asked) and cancels the engine.
template <class Response>
void StreamingCall<Response>::stop_locked() {
  if (broken_) return;
  broken_ = true;
  stop_asked_ = Clock::now();
  token_.cancel();
}

template <class Response>
void StreamingCall<Response>::write(Response&& message, size_t held_bytes) {
  std::unique_lock lock(mutex_);
  if (!cv_.wait_until(lock, deadline_, [&] { return !in_flight_ || broken_; }))
    throw Error(StatusCode::kDeadlineExceeded,
                "the job's deadline passed while the client was not reading");
  if (broken_) throw Error(StatusCode::kCancelled, "the client cancelled or went away");
  current_ = std::move(message);
  in_flight_ = true;
  in_flight_bytes_ = current_.ByteSizeLong();
  buffered_ += in_flight_bytes_;
  peak_buffered_ = std::max(peak_buffered_, buffered_ + held_bytes);
  const bool chunk = current_.has_chunk();
  if (chunk) {
    ++chunks_;
    bytes_written_ += chunk_payload(current_);
  }
  lock.unlock();
  this->StartWrite(&current_);
  if (chunk) publish_progress();
}

template <class Response>
uint64_t StreamingCall<Response>::chunks() const {
  std::lock_guard lock(mutex_);
  return chunks_;
}

// The running job's record follows its stream (operators and tests watch a slow reader's job).
template <class Response>
void StreamingCall<Response>::publish_progress() {
  std::lock_guard lock(mutex_);
  const uint64_t chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
  service_->update_job(id_, [&](JobRecord& r) {
    r.chunks = chunks;
    r.bytes_written = bytes;
    r.peak_buffered_bytes = peak;
  });
}

template <class Response>
void StreamingCall<Response>::run() {
  const ServerConfig& cfg = service_->config();
  if (!service_->slots().acquire(std::min(deadline_, arrived_ + seconds(cfg.queue_wait_seconds)))) {
    service_->count_refused();
    finish({grpc::StatusCode::RESOURCE_EXHAUSTED,
            "max_jobs: no job slot became free within " + std::to_string(cfg.queue_wait_seconds) +
                " s (" + std::to_string(cfg.max_jobs) + " jobs running); retry later"},
           "");
    return;
  }
  admitted_ = Clock::now();
  service_->count_started();
  service_->register_job(id_, &token_);
  const JobReport report = job_->run(*this);
  const Clock::time_point job_returned = Clock::now();
  service_->slots().release();
  record_end(report.status, job_returned);
  service_->unregister_job(id_);
  finish(wire::to_grpc(report.status), report.log_fields);
}

template <class Response>
void StreamingCall<Response>::record_end(const Status& status, Clock::time_point job_returned) {
  std::lock_guard lock(mutex_);
  const auto stop = stop_asked_;
  const uint64_t chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
  const std::string code = wire::grpc_code_name(wire::to_grpc(status).error_code());
  service_->update_job(id_, [&](JobRecord& r) {
    r.running = false;
    r.status = code;
    r.stop_asked = stop;
    r.engine_stopped = job_returned;
    r.chunks = chunks;
    r.bytes_written = bytes;
    r.peak_buffered_bytes = peak;
  });
}

template <class Response>
void StreamingCall<Response>::finish(const grpc::Status& status, const std::string& job_fields) {
  uint64_t chunks = 0;
  {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !in_flight_; });
    chunks = chunks_;
  }
  std::string fields = "request_id=" + quoted(request_id_);
  for (const std::string& f : {job_->request_fields(), job_fields})
    if (!f.empty()) fields += " " + f;
  fields += " chunks=" + std::to_string(chunks);
  service_->log().line(request_line(rpc_, id_, fields, arrived_, status));
  this->Finish(status);
}

template class StreamingCall<v1::VoxelizeResponse>;
template class StreamingCall<v1::RasterizeResponse>;

}  // namespace topovox::service
