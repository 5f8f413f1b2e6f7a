// Order statistics of a latency sample set (nearest-rank percentiles).
#pragma once

#include <vector>

namespace hil::tools {

struct LatencySummary {
  std::size_t count = 0;
  double min = 0.0;
  double median = 0.0;
  double p90 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  double mean = 0.0;
};

// Summary of `values` (any unit); all zero if empty.
LatencySummary summarize(std::vector<double> values);

}  // namespace hil::tools
