#include "hil/monitor/loop_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <spdlog/fmt/fmt.h>

namespace hil::monitor {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

// Bits of hil::ActuatorOutput::status (idl/hil/ActuatorOutput.idl).
// Bit of hil::ControllerDiagnostics::guard_flags
// (controller/include/hil/controller/controller.hpp).
constexpr std::uint32_t kCommandLimited = 2u;
constexpr std::uint32_t kInDeadBand = 1u, kBacklashHolding = 2u, kSaturated = 4u, kRateLimited = 8u;

void check(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("live metrics: ") + what);
}

// Reversals of delta over the window: the steps where delta turns around, with delta there.
struct Reversal {
  double t_s;
  double delta_rad;
};

LimitCycle detect_limit_cycle(const std::deque<LoopSample>& window,
                              const LoopMetricsOptions& options) {
  LimitCycle cycle;
  std::vector<Reversal> reversals;
  int direction = 0;  // sign of the last motion of delta that exceeded the resolution
  double anchor = 0;  // delta where the current motion was last confirmed
  Reversal extreme{0, 0};
  bool started = false;
  for (const LoopSample& s : window) {
    if (!started) {
      anchor = s.delta_rad;
      extreme = {s.t_s, s.delta_rad};
      started = true;
      continue;
    }
    const double change = s.delta_rad - anchor;
    if (std::abs(change) < options.delta_resolution_rad) continue;
    const int now = change > 0 ? 1 : -1;
    if (direction != 0 && now != direction) reversals.push_back(extreme);  // turned at the extreme
    if (now != direction ||
        (now > 0 ? s.delta_rad >= extreme.delta_rad : s.delta_rad <= extreme.delta_rad)) {
      extreme = {s.t_s, s.delta_rad};
    }
    direction = now;
    anchor = s.delta_rad;
  }
  cycle.reversals = reversals.size();
  if (reversals.size() < 2) return cycle;
  std::vector<double> half_periods;
  double swing_sum = 0;
  for (std::size_t i = 1; i < reversals.size(); ++i) {
    half_periods.push_back(reversals[i].t_s - reversals[i - 1].t_s);
    swing_sum += std::abs(reversals[i].delta_rad - reversals[i - 1].delta_rad);
  }
  const double n = static_cast<double>(half_periods.size());
  double mean = 0;
  for (const double h : half_periods) mean += h;
  mean /= n;
  double var = 0;
  for (const double h : half_periods) var += (h - mean) * (h - mean);
  var /= n;
  cycle.period_s = 2 * mean;
  cycle.amplitude_rad = swing_sum / n / 2;
  cycle.half_period_cv = mean > 0 ? std::sqrt(var) / mean : 0;
  cycle.detected = cycle.reversals >= options.min_reversals &&
                   cycle.half_period_cv <= options.max_half_period_cv &&
                   cycle.amplitude_rad >= options.min_amplitude_rad;
  return cycle;
}

}  // namespace

LoopMetrics::LoopMetrics(LoopMetricsOptions options) : options_(options) {
  check(options_.window_s > 0 && options_.window_s <= 3600, "window_s must be in (0, 3600] s");
  check(options_.delta_resolution_rad >= 0, "delta_resolution_rad must be >= 0");
  check(options_.min_reversals >= 2, "min_reversals must be >= 2");
  check(options_.max_half_period_cv >= 0, "max_half_period_cv must be >= 0");
  check(options_.min_amplitude_rad >= 0, "min_amplitude_rad must be >= 0");
}

bool LoopMetrics::add(const LoopSample& sample) {
  if (!window_.empty() && sample.step <= window_.back().step) return false;
  window_.push_back(sample);
  // Keep the steps with t > t_newest - window_s: a window of exactly window_s / dt steps.
  while (window_.size() > 1 && window_.front().t_s <= sample.t_s - options_.window_s) {
    window_.pop_front();
  }
  return true;
}

LoopMetricsSnapshot LoopMetrics::snapshot() const {
  LoopMetricsSnapshot m;
  if (window_.empty()) return m;
  m.steps = window_.size();
  m.last_step = window_.back().step;
  m.span_s = window_.back().t_s - window_.front().t_s;
  m.missing = (window_.back().step - window_.front().step + 1) - m.steps;
  double sum_e2 = 0;
  std::uint64_t dead = 0, hold = 0, sat = 0, rate = 0, u_limited = 0;
  for (const LoopSample& s : window_) {
    const double e = s.gamma_rad - s.gamma_d_rad;
    sum_e2 += e * e;
    m.max_abs_error_rad = std::max(m.max_abs_error_rad, std::abs(e));
    dead += (s.actuator_status & kInDeadBand) != 0;
    hold += (s.actuator_status & kBacklashHolding) != 0;
    sat += (s.actuator_status & kSaturated) != 0;
    rate += (s.actuator_status & kRateLimited) != 0;
    u_limited += (s.guard_flags & kCommandLimited) != 0;
  }
  const double n = static_cast<double>(m.steps);
  m.rms_error_rad = std::sqrt(sum_e2 / n);
  m.dead_band_fraction = static_cast<double>(dead) / n;
  m.backlash_hold_fraction = static_cast<double>(hold) / n;
  m.saturated_fraction = static_cast<double>(sat) / n;
  m.rate_limited_fraction = static_cast<double>(rate) / n;
  m.u_limited_fraction = static_cast<double>(u_limited) / n;
  m.limit_cycle = detect_limit_cycle(window_, options_);
  return m;
}

void LoopMetrics::reset() {
  window_.clear();
}

std::string format(const LoopMetricsSnapshot& m) {
  if (m.steps == 0) return "metrics: no step yet";
  std::string text = fmt::format(
      "last {:.1f} s: rms e {:.3f} deg  max |e| {:.3f} deg  dead band {:.0f}%  backlash hold "
      "{:.0f}%  saturated {:.0f}%",
      m.span_s, m.rms_error_rad * kDeg, m.max_abs_error_rad * kDeg, 100 * m.dead_band_fraction,
      100 * m.backlash_hold_fraction, 100 * m.saturated_fraction);
  if (m.rate_limited_fraction > 0)
    text += fmt::format("  rate limited {:.0f}%", 100 * m.rate_limited_fraction);
  if (m.u_limited_fraction > 0)
    text += fmt::format("  u clipped {:.0f}%", 100 * m.u_limited_fraction);
  if (m.limit_cycle.detected) {
    text += fmt::format("  LIMIT CYCLE period {:.3f} s amplitude {:.3f} deg",
                        m.limit_cycle.period_s, m.limit_cycle.amplitude_rad * kDeg);
  } else {
    text += fmt::format("  no limit cycle ({} reversals)", m.limit_cycle.reversals);
  }
  if (m.missing > 0) text += fmt::format("  ({} steps missing)", m.missing);
  return text;
}

std::string to_json_text(const LoopMetricsSnapshot& m) {
  // Numbers in %.9g: enough for a display, and never "nan" (every field is finite by construction
  // when steps > 0; 0 otherwise).
  return fmt::format(
      "{{\"steps\":{},\"last_step\":{},\"span_s\":{:.9g},\"missing\":{},"
      "\"rms_error_rad\":{:.9g},\"rms_error_deg\":{:.9g},\"max_abs_error_rad\":{:.9g},"
      "\"max_abs_error_deg\":{:.9g},\"dead_band_fraction\":{:.9g},"
      "\"backlash_hold_fraction\":{:.9g},\"saturated_fraction\":{:.9g},"
      "\"rate_limited_fraction\":{:.9g},\"u_limited_fraction\":{:.9g},"
      "\"limit_cycle\":{{\"detected\":{},\"reversals\":{},\"period_s\":{:.9g},"
      "\"amplitude_rad\":{:.9g},\"amplitude_deg\":{:.9g},\"half_period_cv\":{:.9g}}}}}",
      m.steps, m.last_step, m.span_s, m.missing, m.rms_error_rad, m.rms_error_rad * kDeg,
      m.max_abs_error_rad, m.max_abs_error_rad * kDeg, m.dead_band_fraction,
      m.backlash_hold_fraction, m.saturated_fraction, m.rate_limited_fraction, m.u_limited_fraction,
      m.limit_cycle.detected ? "true" : "false", m.limit_cycle.reversals, m.limit_cycle.period_s,
      m.limit_cycle.amplitude_rad, m.limit_cycle.amplitude_rad * kDeg,
      m.limit_cycle.half_period_cv);
}

}  // namespace hil::monitor
