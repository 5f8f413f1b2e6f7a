#pragma once

// Actuator-nonlinearity stages: command u (rad) -> actual deflection delta (rad), after Lv, Sun,
// Liu and Wang (2016), eqs (2)-(6), Example 9 = eq (48) and Example 10 = eq (49), plus the limits
// a real servo adds (saturation, rate limit, first-order lag). Each stage is a discrete-time
// system evaluated once per control step k at time t_k with step dt; the runner holds the chain's
// output over the step (zero-order hold). Angles are in rad: the paper's backlash 1/57.3 is one
// degree in rad, so its dead-zone breakpoint 0.35 is 0.35 rad = 20.05 deg.

#include <cstdint>

namespace hil::actuator {

// What a stage did on its last step; a Chain reports the OR over its stages.
enum StatusBit : std::uint32_t {
  kInDeadBand = 1u,       // dead zone: -b_l < u < b_r, output 0
  kBacklashHolding = 2u,  // backlash: play not taken up, output held at delta_{k-1}
  kSaturated = 4u,        // saturation: input outside [min, max], output clamped
  kRateLimited = 8u,      // rate limit: |u - delta_{k-1}| > rate dt, step clamped
  // Not a stage's: the actuator node's last sample of a run, the safe command it goes to on stop,
  // abort, lost clock or lost peer (scenario safe_state.*, docs/rig-integration.md). Its stamp is
  // the step after the last one computed; consumers apply it (a rig) or ignore it, never count it.
  kSafeState = 16u,
};

// One stage of the chain. Implementations are deterministic functions of (params, history,
// input, t, dt): no clocks, no global state.
class Stage {
 public:
  virtual ~Stage() = default;
  // Advances one control step: input (rad) at t_s (s) with step dt_s (s); returns the output (rad).
  virtual double step(double input, double t_s, double dt_s) = 0;
  // Back to the state after construction.
  virtual void reset() = 0;
  // StatusBit flags set on the last step (0 after construction or reset()).
  virtual std::uint32_t status() const = 0;
  virtual const char* name() const = 0;
};

// Eq (3) with constant slopes (k(u, t) = slope_right for u >= b_r, slope_left for u <= -b_l):
//   delta = slope_right (u - b_r)   for u >= b_r
//         = 0                       for -b_l < u < b_r
//         = slope_left (u + b_l)    for u <= -b_l
// with b_r = break_right_rad > 0, b_l = break_left_rad > 0 (asymmetric allowed), slopes > 0.
// The defaults are Example 9, eq (48): slopes 1.2, b_r = b_l = 0.35 rad.
struct DeadZoneParams {
  double slope_right = 1.2, slope_left = 1.2, break_right_rad = 0.35, break_left_rad = 0.35;
};

// Eq (5), the backlash (play) operator with constant slope k > 0, B_r = right_rad > 0,
// B_l = left_rad < 0. Discrete form (the input moves between samples, so "u' > 0" of eq (5)
// becomes "the lower line k(u - B_r) has caught up with the held output"):
//   delta_k = min(k (u_k - B_l), max(k (u_k - B_r), delta_{k-1})),  delta_{-1} = initial_output.
// The output follows k (u - B_r) while u increases, k (u - B_l) while u decreases, and holds
// delta_{k-1} (kBacklashHolding) while the play B_r - B_l is being crossed after a reversal.
// The defaults are Example 10, eq (49): k = 1.2, B_r = 1/57.3 rad, B_l = -1/57.3 rad.
struct BacklashParams {
  double slope = 1.2, right_rad = 1.0 / 57.3, left_rad = -1.0 / 57.3, initial_output_rad = 0;
};

// Eq (2), the general form delta = k(u, t) u + eps(u), realised with
//   k(t)   = slope_mean + slope_amplitude sin(slope_frequency t)     (Assumption 2: k > 0)
//   eps(u) = offset_amplitude tanh(u / offset_width)                  (|eps| <= |offset_amplitude|)
// so k_min = slope_mean - |slope_amplitude| must be > 0 and offset_width > 0. With the defaults
// the stage is the identity.
struct GeneralFormParams {
  double slope_mean = 1.0, slope_amplitude = 0, slope_frequency_radps = 0, offset_amplitude_rad = 0,
         offset_width_rad = 0.1;
};

// delta = clamp(u, min, max). Defaults +-25 deg (a typical transport elevator travel).
struct SaturationParams {
  double min_rad = -25.0 * 3.14159265358979323846 / 180.0;
  double max_rad = 25.0 * 3.14159265358979323846 / 180.0;
};

// delta_k = delta_{k-1} + clamp(u_k - delta_{k-1}, -rate dt, +rate dt), so |delta_k - delta_{k-1}|
// <= rate dt holds exactly in floating point. Default 60 deg/s.
struct RateLimitParams {
  double max_rate_radps = 60.0 * 3.14159265358979323846 / 180.0;
  double initial_output_rad = 0;
};

// First-order servo tau y' + y = u, discretised exactly for u held over the step (ZOH):
//   y_k = y_{k-1} + (1 - exp(-dt / tau)) (u_k - y_{k-1}).
struct LagParams {
  double time_constant_s = 0.05;
  double initial_output_rad = 0;
};

// Constructors validate their parameters and throw std::invalid_argument naming the field.

class DeadZone final : public Stage {
 public:
  explicit DeadZone(const DeadZoneParams& params);
  double step(double input, double t_s, double dt_s) override;
  void reset() override { status_ = 0; }
  std::uint32_t status() const override { return status_; }
  const char* name() const override { return "dead_zone"; }
  const DeadZoneParams& params() const { return params_; }

 private:
  DeadZoneParams params_;
  std::uint32_t status_ = 0;
};

class Backlash final : public Stage {
 public:
  explicit Backlash(const BacklashParams& params);
  double step(double input, double t_s, double dt_s) override;
  void reset() override;
  std::uint32_t status() const override { return status_; }
  const char* name() const override { return "backlash"; }
  const BacklashParams& params() const { return params_; }
  double output() const { return output_; }
  // eps_delta of eq (6) on the last step: delta_k - k u_k (0 before the first step).
  double modelling_error() const { return modelling_error_; }

 private:
  BacklashParams params_;
  double output_;
  double modelling_error_ = 0;
  std::uint32_t status_ = 0;
};

class GeneralForm final : public Stage {
 public:
  explicit GeneralForm(const GeneralFormParams& params);
  double step(double input, double t_s, double dt_s) override;
  void reset() override {}
  std::uint32_t status() const override { return 0; }
  const char* name() const override { return "general_form"; }
  const GeneralFormParams& params() const { return params_; }
  // k(t) of eq (2) at t_s, and its bounds k_min, k_max of Assumption 2.
  double slope(double t_s) const;
  double slope_min() const;
  double slope_max() const;

 private:
  GeneralFormParams params_;
};

class Saturation final : public Stage {
 public:
  explicit Saturation(const SaturationParams& params);
  double step(double input, double t_s, double dt_s) override;
  void reset() override { status_ = 0; }
  std::uint32_t status() const override { return status_; }
  const char* name() const override { return "saturation"; }
  const SaturationParams& params() const { return params_; }

 private:
  SaturationParams params_;
  std::uint32_t status_ = 0;
};

class RateLimit final : public Stage {
 public:
  explicit RateLimit(const RateLimitParams& params);
  // Throws std::invalid_argument if dt_s < 0 or is not finite.
  double step(double input, double t_s, double dt_s) override;
  void reset() override;
  std::uint32_t status() const override { return status_; }
  const char* name() const override { return "rate_limit"; }
  const RateLimitParams& params() const { return params_; }
  double output() const { return output_; }

 private:
  RateLimitParams params_;
  double output_;
  std::uint32_t status_ = 0;
};

class FirstOrderLag final : public Stage {
 public:
  explicit FirstOrderLag(const LagParams& params);
  // Throws std::invalid_argument if dt_s < 0 or is not finite.
  double step(double input, double t_s, double dt_s) override;
  void reset() override { output_ = params_.initial_output_rad; }
  std::uint32_t status() const override { return 0; }
  const char* name() const override { return "lag"; }
  const LagParams& params() const { return params_; }
  double output() const { return output_; }

 private:
  LagParams params_;
  double output_;
};

// eps_delta(u) of eq (4) for the dead zone: delta(u) - k u, with k the slope of the side u is on
// (slope_right for u >= 0, slope_left for u < 0):
//   -k_r b_r (u >= b_r),   -k u (-b_l < u < b_r),   +k_l b_l (u <= -b_l).
double dead_zone_modelling_error(const DeadZoneParams& params, double u_rad);
// The bound below eq (4): |eps| <= k_max max(b_r, b_l), k_max = max(slope_right, slope_left).
double dead_zone_error_bound(const DeadZoneParams& params);
// The bound below eq (6): |eps| <= k max(|B_r|, |B_l|), for any output inside the play band
// k (u - B_r) <= delta <= k (u - B_l) (always true after the first step).
double backlash_error_bound(const BacklashParams& params);

}  // namespace hil::actuator
