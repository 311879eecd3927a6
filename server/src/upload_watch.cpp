// The stall watch of uploads in progress (see upload_watch.h).
#include "upload_watch.h"

#include <algorithm>
#include <utility>

namespace topovox::service {

UploadWatch::UploadWatch(double stall_seconds)
    : stall_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(stall_seconds))),
      thread_([this] { run(); }) {}

UploadWatch::~UploadWatch() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void UploadWatch::watch(uint64_t id, std::function<void()> on_stall) {
  {
    std::lock_guard lock(mutex_);
    watched_[id] = {Clock::now(), std::move(on_stall)};
  }
  cv_.notify_all();  // the earliest expiry may have changed
}

void UploadWatch::touch(uint64_t id) {
  std::lock_guard lock(mutex_);
  if (auto it = watched_.find(id); it != watched_.end()) it->second.last = Clock::now();
}

void UploadWatch::forget(uint64_t id) {
  std::lock_guard lock(mutex_);
  watched_.erase(id);
}

// Sleeps until the earliest possible stall, then stops the uploads that did stall.
void UploadWatch::run() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    Clock::time_point next = Clock::time_point::max();
    for (const auto& [id, w] : watched_) next = std::min(next, w.last + stall_);
    if (next == Clock::time_point::max())
      cv_.wait(lock);
    else
      cv_.wait_until(lock, next);
    const Clock::time_point now = Clock::now();
    for (auto it = watched_.begin(); it != watched_.end();) {
      if (now - it->second.last >= stall_) {
        it->second.on_stall();
        it = watched_.erase(it);
      } else {
        ++it;
      }
    }
  }
}

}  // namespace topovox::service
