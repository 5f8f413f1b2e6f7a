#include "stats.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace hil::tools {

namespace {
// Nearest rank: the smallest value with at least `fraction` of the samples at or below it.
double percentile(const std::vector<double>& sorted, double fraction) {
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}
}  // namespace

LatencySummary summarize(std::vector<double> values) {
  LatencySummary summary;
  if (values.empty()) {
    return summary;
  }
  std::sort(values.begin(), values.end());
  summary.count = values.size();
  summary.min = values.front();
  summary.max = values.back();
  summary.median = percentile(values, 0.5);
  summary.p90 = percentile(values, 0.9);
  summary.p99 = percentile(values, 0.99);
  summary.mean =
      std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  return summary;
}

}  // namespace hil::tools
