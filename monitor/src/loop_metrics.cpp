#include "hil/monitor/loop_metrics.hpp"

#include <stdexcept>

namespace hil::monitor {

LoopMetrics::LoopMetrics(LoopMetricsOptions options) : options_(options) {}
bool LoopMetrics::add(const LoopSample& sample) {
  if (!window_.empty() && sample.step <= window_.back().step) return false;
  window_.push_back(sample);
  return true;
}
LoopMetricsSnapshot LoopMetrics::snapshot() const { return {}; }
void LoopMetrics::reset() { window_.clear(); }
std::string format(const LoopMetricsSnapshot&) { return ""; }
std::string to_json_text(const LoopMetricsSnapshot&) { return "{}"; }

}  // namespace hil::monitor
