// Uploads that stall: a client that opens an UploadScene and then sends nothing holds the parts
// it has sent (counted in the bound of all uploads). One thread stops every upload that has
// received nothing for the stall limit (--max-stall-seconds). Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <unordered_map>

namespace topovox::service {

class UploadWatch {
 public:
  explicit UploadWatch(double stall_seconds);
  ~UploadWatch();
  UploadWatch(const UploadWatch&) = delete;
  UploadWatch& operator=(const UploadWatch&) = delete;

  // Starts the clock of upload `id`; `on_stall` runs (once, on the watch's thread, under its
  // lock) when it stalls. Every received part calls touch(); forget() ends the watch, after
  // which `on_stall` is never called.
  void watch(uint64_t id, std::function<void()> on_stall);
  void touch(uint64_t id);
  void forget(uint64_t id);

 private:
  using Clock = std::chrono::steady_clock;
  struct Watched {
    Clock::time_point last;
    std::function<void()> on_stall;
  };
  void run();

  const Clock::duration stall_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::unordered_map<uint64_t, Watched> watched_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace topovox::service
