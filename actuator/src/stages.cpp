#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hil/actuator/stages.hpp"

namespace hil::actuator {
namespace {

[[noreturn]] void invalid(const char* params, const char* field, const std::string& rule,
                          double value) {
  throw std::invalid_argument(std::string(params) + "." + field + " " + rule + ", got " +
                              std::to_string(value));
}

// Written as !(v > 0) so NaN fails too.
void require_positive(const char* params, const char* field, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    invalid(params, field, "must be finite and > 0", value);
}

void require_finite(const char* params, const char* field, double value) {
  if (!std::isfinite(value)) invalid(params, field, "must be finite", value);
}

void require_step(const char* stage, double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument(std::string(stage) + "::step: dt_s must be finite and >= 0, got " +
                                std::to_string(dt_s));
  }
}

}  // namespace

// ---- Dead zone, eq (3) ----------------------------------------------------------------------

DeadZone::DeadZone(const DeadZoneParams& p) : params_(p) {
  require_positive("DeadZoneParams", "slope_right", p.slope_right);
  require_positive("DeadZoneParams", "slope_left", p.slope_left);
  require_positive("DeadZoneParams", "break_right_rad", p.break_right_rad);
  require_positive("DeadZoneParams", "break_left_rad", p.break_left_rad);
}

double DeadZone::step(double u, double /*t_s*/, double /*dt_s*/) {
  const DeadZoneParams& p = params_;
  status_ = 0;
  if (u >= p.break_right_rad) return p.slope_right * (u - p.break_right_rad);
  if (u <= -p.break_left_rad) return p.slope_left * (u + p.break_left_rad);
  status_ = kInDeadBand;
  return 0.0;
}

double dead_zone_modelling_error(const DeadZoneParams& p, double u) {
  // eq (4), written out rather than as delta - k u so each branch is the paper's expression.
  if (u >= p.break_right_rad) return -p.slope_right * p.break_right_rad;
  if (u <= -p.break_left_rad) return p.slope_left * p.break_left_rad;
  return -(u >= 0.0 ? p.slope_right : p.slope_left) * u;
}

double dead_zone_error_bound(const DeadZoneParams& p) {
  return std::max(p.slope_right, p.slope_left) *
         std::max(std::abs(p.break_right_rad), std::abs(p.break_left_rad));
}

// ---- Backlash, eq (5) -----------------------------------------------------------------------

Backlash::Backlash(const BacklashParams& p) : params_(p), output_(p.initial_output_rad) {
  require_positive("BacklashParams", "slope", p.slope);
  require_positive("BacklashParams", "right_rad", p.right_rad);
  if (!(p.left_rad < 0.0) || !std::isfinite(p.left_rad)) {
    invalid("BacklashParams", "left_rad", "must be finite and < 0", p.left_rad);
  }
  require_finite("BacklashParams", "initial_output_rad", p.initial_output_rad);
}

double Backlash::step(double u, double /*t_s*/, double /*dt_s*/) {
  const double k = params_.slope;
  const double lower = k * (u - params_.right_rad);  // the line followed while u increases
  const double upper = k * (u - params_.left_rad);   // the line followed while u decreases
  status_ = 0;
  if (output_ < lower) {
    output_ = lower;  // driven up: the right face of the play is in contact
  } else if (output_ > upper) {
    output_ = upper;  // driven down: the left face is in contact
  } else if (output_ > lower && output_ < upper) {
    status_ = kBacklashHolding;  // inside the play: delta(t-) of eq (5)
  }
  // (output_ == lower or == upper: in contact, u at rest; delta is held but the play is taken up.)
  modelling_error_ = output_ - k * u;  // eq (6)
  return output_;
}

void Backlash::reset() {
  output_ = params_.initial_output_rad;
  modelling_error_ = 0;
  status_ = 0;
}

double backlash_error_bound(const BacklashParams& p) {
  return p.slope * std::max(std::abs(p.right_rad), std::abs(p.left_rad));
}

// ---- General form, eq (2) -------------------------------------------------------------------

GeneralForm::GeneralForm(const GeneralFormParams& p) : params_(p) {
  require_finite("GeneralFormParams", "slope_mean", p.slope_mean);
  require_finite("GeneralFormParams", "slope_amplitude", p.slope_amplitude);
  require_finite("GeneralFormParams", "slope_frequency_radps", p.slope_frequency_radps);
  require_finite("GeneralFormParams", "offset_amplitude_rad", p.offset_amplitude_rad);
  require_positive("GeneralFormParams", "offset_width_rad", p.offset_width_rad);
  // Assumption 2 needs k(u, t) >= k_min > 0 for all t.
  if (!(p.slope_mean - std::abs(p.slope_amplitude) > 0.0)) {
    invalid("GeneralFormParams", "slope_mean",
            "must exceed |slope_amplitude| (k(t) > 0, Assumption 2)", p.slope_mean);
  }
}

double GeneralForm::slope(double t_s) const {
  return params_.slope_mean +
         params_.slope_amplitude * std::sin(params_.slope_frequency_radps * t_s);
}
double GeneralForm::slope_min() const {
  return params_.slope_mean - std::abs(params_.slope_amplitude);
}
double GeneralForm::slope_max() const {
  return params_.slope_mean + std::abs(params_.slope_amplitude);
}

double GeneralForm::step(double u, double t_s, double /*dt_s*/) {
  return slope(t_s) * u + params_.offset_amplitude_rad * std::tanh(u / params_.offset_width_rad);
}

// ---- Saturation -----------------------------------------------------------------------------

Saturation::Saturation(const SaturationParams& p) : params_(p) {
  require_finite("SaturationParams", "min_rad", p.min_rad);
  require_finite("SaturationParams", "max_rad", p.max_rad);
  if (!(p.min_rad < p.max_rad)) {
    invalid("SaturationParams", "max_rad", "must be > min_rad (" + std::to_string(p.min_rad) + ")",
            p.max_rad);
  }
}

double Saturation::step(double u, double /*t_s*/, double /*dt_s*/) {
  status_ = 0;
  if (u > params_.max_rad) {
    status_ = kSaturated;
    return params_.max_rad;
  }
  if (u < params_.min_rad) {
    status_ = kSaturated;
    return params_.min_rad;
  }
  return u;
}

// ---- Rate limit -----------------------------------------------------------------------------

RateLimit::RateLimit(const RateLimitParams& p) : params_(p), output_(p.initial_output_rad) {
  require_positive("RateLimitParams", "max_rate_radps", p.max_rate_radps);
  require_finite("RateLimitParams", "initial_output_rad", p.initial_output_rad);
}

double RateLimit::step(double u, double /*t_s*/, double dt_s) {
  require_step("RateLimit", dt_s);
  const double max_step = params_.max_rate_radps * dt_s;
  const double previous = output_;
  const double change = u - previous;
  status_ = 0;
  if (change > max_step) {
    status_ = kRateLimited;
    output_ = previous + max_step;
    // previous + max_step is rounded; step back ulp by ulp until the realised change, as anyone
    // will measure it (output - previous), is within the limit. At most a couple of iterations.
    while (output_ - previous > max_step) {
      output_ = std::nextafter(output_, -std::numeric_limits<double>::infinity());
    }
  } else if (change < -max_step) {
    status_ = kRateLimited;
    output_ = previous - max_step;
    while (output_ - previous < -max_step) {
      output_ = std::nextafter(output_, std::numeric_limits<double>::infinity());
    }
  } else {
    output_ = u;
  }
  return output_;
}

void RateLimit::reset() {
  output_ = params_.initial_output_rad;
  status_ = 0;
}

// ---- First-order lag ------------------------------------------------------------------------

FirstOrderLag::FirstOrderLag(const LagParams& p) : params_(p), output_(p.initial_output_rad) {
  require_positive("LagParams", "time_constant_s", p.time_constant_s);
  require_finite("LagParams", "initial_output_rad", p.initial_output_rad);
}

double FirstOrderLag::step(double u, double /*t_s*/, double dt_s) {
  require_step("FirstOrderLag", dt_s);
  // 1 - exp(-dt/tau) as -expm1(-dt/tau): no cancellation when dt << tau (1 ms vs 50 ms).
  const double gain = -std::expm1(-dt_s / params_.time_constant_s);
  output_ += gain * (u - output_);
  return output_;
}

}  // namespace hil::actuator
