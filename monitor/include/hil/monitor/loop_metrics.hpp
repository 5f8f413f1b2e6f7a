// Live control metrics of the loop, over a sliding window of the latest steps (issue 6): what the
// monitor's watch, dashboard, recording and report show about the loop's health, beyond the
// topics themselves. Pure computation (standard library, fmt for the text), fed one step at a time.
//
//   e_k = gamma_k - gamma_d,k                                   tracking error [rad]
//   rms_e = sqrt(mean over the window of e_k^2),  max_e = max |e_k|
//   dead_band_fraction     = share of the window's steps with actuator status bit 1 (in dead band)
//   backlash_hold_fraction = share with bit 2 (backlash holding: delta does not follow u)
//   saturated_fraction     = share with bit 4 (|delta| at the deflection limit)
//   rate_limited_fraction  = share with bit 8
//   u_limited_fraction     = share with controller guard bit 2 (the law's u clipped to the limit)
//
// Limit cycle (a sustained oscillation of delta, the classic symptom of a dead band or backlash
// inside a loop with integral or adaptive action): a reversal of delta is a step where the sign of
// delta_k - delta_{k-1} changes (changes smaller than the resolution are ignored). Over the window,
// a limit cycle is reported when
//   - there are at least min_reversals reversals,
//   - the half-periods between successive reversals are regular: their coefficient of variation
//     (standard deviation / mean) is at most max_half_period_cv,
//   - and the mean peak-to-peak swing of delta between reversals is at least min_amplitude_rad * 2.
// Its period is twice the mean half-period; its amplitude is half the mean peak-to-peak swing.
#pragma once

#include <cstdint>
#include <deque>
#include <string>

namespace hil::monitor {

// One step of the loop as the monitor sees it (joined from PlantState, ControllerDiagnostics and
// ActuatorOutput of the same step; docs/topics.md). Angles rad, rates rad/s, time s.
struct LoopSample {
  std::uint64_t run_id = 0;  // StepStamp.run_id: a new run on the domain has another
  std::uint64_t step = 0;
  double t_s = 0;
  double gamma_d_rad = 0, gamma_rad = 0, theta_rad = 0, q_radps = 0, alpha_rad = 0;
  double u_rad = 0, delta_rad = 0;
  double zeta = 0, nussbaum = 0;
  double delta_hat1 = 0, delta_hat2 = 0, delta_hat3 = 0;
  double w1_norm = 0, w2_norm = 0, w3_norm = 0;
  std::uint32_t actuator_status = 0, guard_flags = 0;
};

struct LoopMetricsOptions {
  double window_s = 2.0;               // [s] length of the sliding window, (0, 3600]
  double delta_resolution_rad = 1e-6;  // [rad] changes of delta below this are not motion
  std::size_t min_reversals = 6;       // limit cycle: reversals needed in the window
  double max_half_period_cv = 0.25;    // limit cycle: regularity of the half-periods
  double min_amplitude_rad = 1.0e-3;   // [rad] limit cycle: smallest amplitude (0.057 deg)
};

struct LimitCycle {
  bool detected = false;
  std::size_t reversals = 0;  // reversals of delta in the window
  double period_s = 0;        // 2 * mean half-period (when reversals >= 2)
  double amplitude_rad = 0;   // half the mean peak-to-peak swing between reversals
  double half_period_cv = 0;  // coefficient of variation of the half-periods
};

struct LoopMetricsSnapshot {
  std::uint64_t steps = 0;      // steps in the window
  std::uint64_t last_step = 0;  // the newest step in the window
  double span_s = 0;            // t of the newest minus t of the oldest step in the window
  std::uint64_t missing = 0;    // steps absent from the window (a monitor that lost samples)
  double rms_error_rad = 0, max_abs_error_rad = 0;
  double dead_band_fraction = 0, backlash_hold_fraction = 0, saturated_fraction = 0,
         rate_limited_fraction = 0, u_limited_fraction = 0;
  LimitCycle limit_cycle;
};

class LoopMetrics {
 public:
  explicit LoopMetrics(LoopMetricsOptions options = {});  // throws std::invalid_argument
  // Steps arrive in increasing order; a step at or before the newest one is ignored (returns
  // false), a gap is allowed (counted in `missing`).
  bool add(const LoopSample& sample);
  LoopMetricsSnapshot snapshot() const;
  void reset();
  const LoopMetricsOptions& options() const { return options_; }

 private:
  LoopMetricsOptions options_;
  std::deque<LoopSample> window_;
};

// One line of text ("rms e 0.123 deg  max 0.456 deg  dead band 12%  ...") and JSON (keys as in
// docs/monitor.md, angles in rad and deg).
std::string format(const LoopMetricsSnapshot& snapshot);
std::string to_json_text(const LoopMetricsSnapshot& snapshot);

}  // namespace hil::monitor
