// Bounded concurrency with a bounded queue and a bounded wait (see job_slots.h).
#include "job_slots.h"

namespace topovox::service {

bool JobSlots::try_enqueue() {
  std::lock_guard lock(mutex_);
  if (queued_ >= max_queued_ && running_ >= max_running_) return false;
  if (queued_ + running_ >= max_running_ + max_queued_) return false;
  ++queued_;
  return true;
}

bool JobSlots::acquire(Clock::time_point until) {
  std::unique_lock lock(mutex_);
  const bool ok = cv_.wait_until(lock, until, [&] { return running_ < max_running_ || stop_; });
  --queued_;
  if (!ok || stop_) return false;
  ++running_;
  return true;
}

void JobSlots::release() {
  {
    std::lock_guard lock(mutex_);
    --running_;
  }
  cv_.notify_all();
}

void JobSlots::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
}

std::pair<int, int> JobSlots::usage() const {
  std::lock_guard lock(mutex_);
  return {running_, queued_};
}

}  // namespace topovox::service
