// A log-linear histogram of nanosecond durations in the manner of HdrHistogram: values below 2048
// are exact, larger ones land in one of 1024 sub-buckets per power of two (relative error under
// 0.1%), so percentiles need no stored samples and histograms merge by adding counts.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

namespace topovox::load {

class Histogram {
 public:
  static constexpr int kMaxShift = 40;  // values up to 2^51 ns (26 days); larger are clamped
  Histogram() : counts_(2048 + size_t(kMaxShift) * 1024, 0) {}

  void record(uint64_t ns) {
    ++counts_[index(ns)];
    ++count_;
    sum_ += double(ns);
    min_ = std::min(min_, ns);
    max_ = std::max(max_, ns);
  }
  void merge(const Histogram& o) {
    for (size_t i = 0; i < counts_.size(); ++i) counts_[i] += o.counts_[i];
    count_ += o.count_;
    sum_ += o.sum_;
    min_ = std::min(min_, o.min_);
    max_ = std::max(max_, o.max_);
  }
  uint64_t count() const { return count_; }
  uint64_t min() const { return count_ ? min_ : 0; }
  uint64_t max() const { return max_; }
  double mean() const { return count_ ? sum_ / double(count_) : 0; }

  // The smallest recorded value v (to the bucket's precision) with at least p% of the values
  // <= v; p = 100 is the exact maximum.
  uint64_t percentile(double p) const {
    if (count_ == 0) return 0;
    if (p >= 100) return max_;
    const uint64_t rank = std::max<uint64_t>(1, uint64_t(double(count_) * p / 100.0 + 0.5));
    uint64_t seen = 0;
    for (size_t i = 0; i < counts_.size(); ++i) {
      seen += counts_[i];
      if (seen >= rank) return std::min(max_, std::max(min_, upper(i)));
    }
    return max_;
  }

  // Bucket index of `v` and the largest value of a bucket (exposed for the tests).
  static size_t index(uint64_t v) {
    if (v < 2048) return size_t(v);
    int shift = int(std::bit_width(v)) - 11;
    if (shift > kMaxShift) {
      shift = kMaxShift;
      v = (uint64_t{2048} << kMaxShift) - 1;
    }
    const uint64_t top = v >> shift;  // in [1024, 2047]
    return 2048 + size_t(shift - 1) * 1024 + size_t(top - 1024);
  }
  static uint64_t upper(size_t i) {
    if (i < 2048) return i;
    const int shift = int((i - 2048) / 1024) + 1;
    const uint64_t top = 1024 + (i - 2048) % 1024;
    return ((top + 1) << shift) - 1;
  }

 private:
  std::vector<uint64_t> counts_;
  uint64_t count_ = 0;
  double sum_ = 0;
  uint64_t min_ = UINT64_MAX;
  uint64_t max_ = 0;
};

}  // namespace topovox::load
