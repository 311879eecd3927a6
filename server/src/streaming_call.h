// The base of the server's streaming calls (Voxelize, Rasterize): admission (draining, the
// bounded queue for a job slot), the job's deadline, the wait for a slot, one write in flight with
// backpressure and a bound on how long a write may wait for a client that reads nothing,
// OnWriteDone/OnCancel, the job record, and the finish with its log line. Each call supplies its
// job, which parses the request bytes itself; the reactor only flips flags, the job's worker
// thread does the rest and is the only one to start writes and to Finish.
#pragma once

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "service.h"
#include "topovox/status.h"
#include "topovox/voxelize.h"

namespace topovox::service {

template <class Response>
class StreamingCall;

// What a job returns: its outcome and its part of the request's log line.
struct JobReport {
  Status status;
  std::string log_fields;  // "key=value key=value", what the job found out (scene, grid, ...)
};

template <class Response>
class StreamingJob {
 public:
  virtual ~StreamingJob() = default;
  // The log fields the request gives ("request_id=\"x\" size=64x64 paths=3"), also for a call
  // refused before its job ran (then from what is known without parsing).
  virtual std::string request_fields() const = 0;
  // Runs the job on the call's worker thread with a job slot held, writing its messages through
  // `call`. Does not throw: a failure is the report's status (see guarded()).
  virtual JobReport run(StreamingCall<Response>& call) = 0;
};

template <class Response>
class StreamingCall final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  // Refuses the call at once (RESOURCE_EXHAUSTED when the caller's token has all its max_jobs
  // in progress, UNAVAILABLE while draining, RESOURCE_EXHAUSTED when max_jobs run and max_queued
  // wait) or starts its worker, which waits for a slot and runs `job`. `caller`: whom the token
  // gate admitted.
  StreamingCall(VoxelizerService* service, grpc::CallbackServerContext* context, const char* rpc,
                Caller caller, std::unique_ptr<StreamingJob<Response>> job);

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override { delete this; }

  // --- for the job, on the worker thread ---
  // Writes one message once the previous write has completed, so that a slow reader blocks the
  // job here (backpressure). `held_bytes`: what the job holds besides, counted in the job
  // record's peak. Throws Error(kDeadlineExceeded) when the deadline passes first,
  // Error(kResourceExhausted) when the previous write has waited --max-stall-seconds for the
  // client to read, and Error(kCancelled) when the client has cancelled or gone.
  void write(const Response& message, size_t held_bytes = 0);
  CancelToken& token() { return token_; }
  const Caller& caller() const { return caller_; }
  VoxelizerService& service() { return *service_; }
  Clock::time_point arrived() const { return arrived_; }
  Clock::time_point admitted() const { return admitted_; }
  uint64_t chunks() const;  // chunk messages handed to gRPC so far

 private:
  void run();  // the worker
  void stop_locked();
  void stop();  // cancel_all's: as a client's cancel
  void publish_progress();
  void record_end(const Status& status, Clock::time_point job_returned);
  // Waits for the last write (OnWriteDone comes even when the call is cancelled; a client that
  // reads nothing for --max-stall-seconds gets the call cancelled instead, so that gRPC does not
  // keep it), logs the request and finishes; the reactor may be deleted from then on.
  void finish(const grpc::Status& status, const std::string& job_fields);

  VoxelizerService* service_;
  grpc::CallbackServerContext* context_;
  const char* rpc_;
  Caller caller_;
  bool holds_token_job_ = false;  // one of the caller's max_jobs, given back by finish()
  std::unique_ptr<StreamingJob<Response>> job_;
  uint64_t id_ = 0;
  Clock::time_point arrived_, admitted_, deadline_;
  CancelToken token_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool in_flight_ = false;
  bool broken_ = false;  // cancelled, or a write failed: nothing more can be sent
  Clock::time_point stop_asked_{};
  Clock::time_point write_started_{};  // of the write in flight
  grpc::ByteBuffer current_;
  size_t in_flight_bytes_ = 0, buffered_ = 0, peak_buffered_ = 0;
  uint64_t chunks_ = 0, bytes_written_ = 0;
};

}  // namespace topovox::service
