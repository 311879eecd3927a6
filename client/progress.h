// The CLI's progress bar, shared by the local and remote paths.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace topovox::cli {

// A progress bar on stderr, shown only on a terminal and only once the job has run a while.
class ProgressBar {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ProgressBar(bool enabled) : enabled_(enabled && isatty(2)), start_(Clock::now()) {}
  void update(double fraction) {
    if (!enabled_ || std::chrono::duration<double>(Clock::now() - start_).count() < 0.5) return;
    const int width = 40, filled = int(fraction * width);
    std::fprintf(stderr, "\r[%.*s%*s] %3d%%", filled, "########################################",
                 width - filled, "", int(fraction * 100));
    shown_ = true;
  }
  void finish() {
    if (shown_) std::fprintf(stderr, "\r%60s\r", "");
  }

 private:
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_;
};

}  // namespace topovox::cli
