// The streaming calls' shared machinery (see streaming_call.h), instantiated for Voxelize and
// Rasterize.
#include "streaming_call.h"

#include <grpcpp/support/proto_buffer_writer.h>

#include <algorithm>
#include <utility>

#include "topovox/wire/chunks.h"
#include "topovox/wire/grpc_status.h"

namespace topovox::service {

namespace {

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
                                       Caller caller, std::unique_ptr<StreamingJob<Response>> job)
    : service_(service),
      context_(context),
      rpc_(rpc),
      caller_(std::move(caller)),
      job_(std::move(job)),
      arrived_(Clock::now()) {
  id_ = service_->next_id();
  if (!caller_.claim_job()) {
    service_->count_token_limited();
    finish({grpc::StatusCode::RESOURCE_EXHAUSTED,
            "max_jobs: this token's limit of " + std::to_string(caller_.limits.max_jobs) +
                " calls in progress (Voxelize and Rasterize, queued or running) is reached; "
                "retry when one has ended"},
           "");
    return;
  }
  holds_token_job_ = true;
  if (grpc::Status admitted = service_->enqueue(); !admitted.ok()) {
    finish(admitted, "");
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
  stop();
}

template <class Response>
void StreamingCall<Response>::stop() {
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
void StreamingCall<Response>::write(const Response& message, size_t held_bytes) {
  std::unique_lock lock(mutex_);
  const Clock::duration stall = seconds(service_->config().max_stall_seconds);
  const Clock::time_point stalled = write_started_ + stall;
  if (!cv_.wait_until(lock, std::min(deadline_, stalled), [&] { return !in_flight_ || broken_; })) {
    if (Clock::now() >= deadline_)
      throw Error(StatusCode::kDeadlineExceeded,
                  "the job's deadline passed while the client was not reading");
    throw Error(StatusCode::kResourceExhausted,
                "the client read nothing for " +
                    std::to_string(int64_t(service_->config().max_stall_seconds)) +
                    " s (--max-stall-seconds); the job was ended to free its slot");
  }
  if (broken_) throw Error(StatusCode::kCancelled, "the client cancelled or went away");
  bool own_buffer = false;
  current_.Clear();
  if (!grpc::SerializationTraits<Response>::Serialize(message, &current_, &own_buffer).ok())
    throw Error(StatusCode::kInternal, "a response message could not be serialized");
  in_flight_ = true;
  write_started_ = Clock::now();
  in_flight_bytes_ = current_.Length();
  buffered_ += in_flight_bytes_;
  peak_buffered_ = std::max(peak_buffered_, buffered_ + held_bytes);
  const bool chunk = message.has_chunk();
  if (chunk) {
    ++chunks_;
    bytes_written_ += chunk_payload(message);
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
// The call's lock is not held while the record is updated (cancel_all takes them the other
// way round).
template <class Response>
void StreamingCall<Response>::publish_progress() {
  uint64_t chunks, bytes, peak;
  {
    std::lock_guard lock(mutex_);
    chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
  }
  service_->update_job(id_, [&](JobRecord& r) {
    r.chunks = chunks;
    r.bytes_written = bytes;
    r.peak_buffered_bytes = peak;
  });
}

template <class Response>
void StreamingCall<Response>::run() {
  if (grpc::Status slot = service_->acquire_slot(arrived_, deadline_); !slot.ok()) {
    finish(slot, "");
    return;
  }
  admitted_ = Clock::now();
  service_->count_started();
  service_->register_job(id_, [this] { stop(); });
  const JobReport report = job_->run(*this);
  const Clock::time_point job_returned = Clock::now();
  service_->slots().release();
  record_end(report.status, job_returned);
  service_->unregister_stop(id_);
  finish(wire::to_grpc(report.status), report.log_fields);
}

template <class Response>
void StreamingCall<Response>::record_end(const Status& status, Clock::time_point job_returned) {
  Clock::time_point stop;
  uint64_t chunks, bytes, peak;
  {
    std::lock_guard lock(mutex_);
    stop = stop_asked_;
    chunks = chunks_, bytes = bytes_written_, peak = peak_buffered_;
  }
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
  bool unread = false;
  {
    std::unique_lock lock(mutex_);
    unread = !cv_.wait_for(lock, seconds(service_->config().max_stall_seconds),
                           [&] { return !in_flight_; });
    chunks = chunks_;
  }
  // A client that still reads nothing: the call is cancelled, so that gRPC does not keep its
  // buffered message (and the call) for a reader that may never come.
  if (unread) context_->TryCancel();
  std::string fields = job_->request_fields();
  if (!job_fields.empty()) fields += " " + job_fields;
  fields += " chunks=" + std::to_string(chunks) + caller_.log_field();
  service_->log().line(request_line(rpc_, id_, fields, arrived_, status));
  if (holds_token_job_) caller_.release_job();
  holds_token_job_ = false;
  this->Finish(status);
}

template class StreamingCall<v1::VoxelizeResponse>;
template class StreamingCall<v1::RasterizeResponse>;

}  // namespace topovox::service
