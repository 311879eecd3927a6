// The server's admission of jobs: at most max_running at once, at most max_queued waiting, each
// waiting a bounded time. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

namespace topovox::service {

class JobSlots {
 public:
  using Clock = std::chrono::steady_clock;
  JobSlots(int max_running, int max_queued) : max_running_(max_running), max_queued_(max_queued) {}
  // Called on the reactor: never blocks. False when running + queued is at its limit.
  bool try_enqueue();
  // On the worker, after try_enqueue: waits for a slot until `until`; false on timeout or stop.
  bool acquire(Clock::time_point until);
  void release();
  // Refuses every waiting and future job (server shutdown).
  void stop();
  std::pair<int, int> usage() const;  // running, queued

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int max_running_, max_queued_;
  int running_ = 0, queued_ = 0;
  bool stop_ = false;
};

}  // namespace topovox::service
