// Timing of real-time runs (docs/realtime.md): a histogram of durations with 1 us bins up to 10 ms
// and 100 us bins up to 1 s (anything longer in one overflow bin, the maximum kept exactly), its
// percentiles, and the 16 coarse bins that the IDL TimingSummary and metrics.json carry. Pure: no
// DDS.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <vector>

namespace hil::common {

// Upper edges [us] of the coarse bins 0..14; bin 15 is everything above 50 ms.
inline constexpr std::array<std::int64_t, 15> kCoarseEdgesUs = {
    1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000};
inline constexpr std::size_t kCoarseBins = kCoarseEdgesUs.size() + 1;

struct TimingStats {
  std::uint64_t count = 0;
  std::int64_t p50_ns = 0;  // upper edge of the bin holding the median
  std::int64_t p99_ns = 0;  // upper edge of the bin holding the 99th percentile
  std::int64_t max_ns = 0;  // exact
  std::array<std::uint64_t, kCoarseBins> coarse{};
};

class DurationHistogram {
 public:
  DurationHistogram();
  // Adds one duration; negative values count as 0.
  void add(std::int64_t ns);
  std::uint64_t count() const { return count_; }
  std::int64_t max_ns() const { return max_ns_; }
  // The upper edge of the bin that holds the q-quantile (0 < q <= 1), capped at the exact maximum;
  // 0 if empty.
  std::int64_t quantile_ns(double q) const;
  TimingStats stats() const;

 private:
  static constexpr std::int64_t kFineBinNs = 1'000;      // 1 us
  static constexpr std::size_t kFineBins = 10'000;       // up to 10 ms
  static constexpr std::int64_t kCoarseBinNs = 100'000;  // 100 us
  static constexpr std::size_t kSlowBins = 9'900;        // 10 ms .. 1 s
  std::vector<std::uint32_t> bins_;                      // fine, then slow, then one overflow
  std::array<std::uint64_t, kCoarseBins> coarse_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

// A DurationHistogram shared between threads (a DDS listener adds, the heartbeat reads).
class SharedDurationHistogram {
 public:
  void add(std::int64_t ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    histogram_.add(ns);
  }
  TimingStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return histogram_.stats();
  }

 private:
  mutable std::mutex mutex_;
  DurationHistogram histogram_;
};

}  // namespace hil::common
