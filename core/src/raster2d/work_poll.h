// Cancellation inside the rasterizer's long loops: work counted in units of about one crossing,
// the cancel token polled every few thousand units (well under a millisecond of work).
#pragma once

#include <cstdint>

#include "topovox/voxelize.h"  // CancelToken

namespace topovox::raster2d::detail {

// One per worker task (not thread-safe). add() throws the token's Error (kCancelled or
// kDeadlineExceeded) once a cancel or the deadline is seen; oneTBB carries it out of the
// parallel loop to the caller.
class WorkPoll {
 public:
  explicit WorkPoll(const CancelToken* token) : token_(token) {}
  void add(uint64_t work) {
    done_ += work;
    if (done_ < kPollEvery) return;
    done_ = 0;
    if (token_) token_->check();
  }

 private:
  static constexpr uint64_t kPollEvery = uint64_t{1} << 14;
  const CancelToken* token_;
  uint64_t done_ = 0;
};

}  // namespace topovox::raster2d::detail
