#include "hil/common/timing.hpp"

#include <algorithm>
#include <cmath>

namespace hil::common {

DurationHistogram::DurationHistogram() : bins_(kFineBins + kSlowBins + 1, 0) {}

void DurationHistogram::add(std::int64_t ns) {
  ns = std::max<std::int64_t>(ns, 0);
  std::size_t bin;
  // Bin i of the fine range holds (i us, (i+1) us]; 0 falls into bin 0.
  const std::int64_t fine = ns <= 0 ? 0 : (ns - 1) / kFineBinNs;
  if (fine < static_cast<std::int64_t>(kFineBins)) {
    bin = static_cast<std::size_t>(fine);
  } else {
    const std::int64_t slow =
        (ns - 1 - static_cast<std::int64_t>(kFineBins) * kFineBinNs) / kCoarseBinNs;
    bin = kFineBins + static_cast<std::size_t>(
                          std::min<std::int64_t>(slow, static_cast<std::int64_t>(kSlowBins)));
  }
  if (bins_[bin] < UINT32_MAX) ++bins_[bin];
  std::size_t coarse = 0;
  while (coarse < kCoarseEdgesUs.size() && ns > kCoarseEdgesUs[coarse] * 1000) ++coarse;
  ++coarse_[coarse];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

std::int64_t DurationHistogram::quantile_ns(double q) const {
  if (count_ == 0) return 0;
  const auto rank =
      static_cast<std::uint64_t>(std::max(1.0, std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      std::int64_t edge;
      if (i < kFineBins) {
        edge = static_cast<std::int64_t>(i + 1) * kFineBinNs;
      } else if (i < kFineBins + kSlowBins) {
        edge = static_cast<std::int64_t>(kFineBins) * kFineBinNs +
               static_cast<std::int64_t>(i - kFineBins + 1) * kCoarseBinNs;
      } else {
        edge = max_ns_;
      }
      return std::min(edge, max_ns_);
    }
  }
  return max_ns_;
}

TimingStats DurationHistogram::stats() const {
  TimingStats s;
  s.count = count_;
  s.p50_ns = quantile_ns(0.5);
  s.p99_ns = quantile_ns(0.99);
  s.max_ns = max_ns_;
  s.coarse = coarse_;
  return s;
}

}  // namespace hil::common
