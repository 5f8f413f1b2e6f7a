#include "hil/controller/pid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::controller {
namespace {

void require(bool condition, const char* what) {
  if (!condition) throw std::invalid_argument(std::string("PidParams: ") + what);
}

bool non_negative_finite(double value) {
  return value >= 0.0 && std::isfinite(value);
}

const PidParams& validated(const PidParams& p) {
  require(std::isfinite(p.f5_nominal_per_s) && p.f5_nominal_per_s != 0.0,
          "f5_nominal_per_s must be finite and non-zero");
  require(std::isfinite(p.elevator_trim_rad), "elevator_trim_rad must be finite");
  require(non_negative_finite(p.kp_gamma) && non_negative_finite(p.ki_gamma_per_s) &&
              non_negative_finite(p.kp_theta_per_s) && non_negative_finite(p.ki_theta_per_s2) &&
              non_negative_finite(p.kq_s),
          "gains must be finite and >= 0");
  require(p.alpha_command_limit_rad > 0.0 && std::isfinite(p.alpha_command_limit_rad),
          "alpha_command_limit_rad must be finite and > 0");
  return p;
}

// Conditional integration: integrate unless the output is saturated on the side the integrand
// pushes towards (all integrators enter their output with a positive sign).
bool may_integrate(double integrand, bool saturated_high, bool saturated_low) {
  return !((saturated_high && integrand > 0.0) || (saturated_low && integrand < 0.0));
}

// Clamp an integral so that ki * integral alone stays within +-limit.
double clamp_integral(double integral, double ki, double limit) {
  if (ki <= 0.0) return integral;
  const double bound = limit / ki;
  return std::clamp(integral, -bound, bound);
}

}  // namespace

PitchCascadePid::PitchCascadePid(const PidParams& params)
    : params_(validated(params)), guard_(params.guard) {}

void PitchCascadePid::reset() {
  state_ = PidState{};
  guard_.reset();
  diagnostics_ = Diagnostics{};
}

double PitchCascadePid::step(const Measurement& m, double dt_s) {
  const PidParams& p = params_;
  const double f5 = p.f5_nominal_per_s;
  const ReferenceSample& r = m.reference;

  // Outer loop: flight path angle -> angle-of-attack demand -> pitch demand. Feed-forward from
  // gamma_dot ~= f5 (theta - gamma): the alpha that makes gamma follow gamma_d_dot.
  const double e_gamma = r.gamma_d_rad - m.gamma_rad;
  const double alpha_demand_unlimited = r.gamma_d_dot_radps / f5 + p.kp_gamma * e_gamma +
                                        p.ki_gamma_per_s * state_.gamma_integral_rad_s;
  const double alpha_limit = p.alpha_command_limit_rad;
  const double alpha_demand = std::clamp(alpha_demand_unlimited, -alpha_limit, alpha_limit);
  const double theta_cmd = m.gamma_rad + alpha_demand;

  // Middle loop: pitch attitude PI -> pitch-rate demand, with the derivative of the pitch
  // feed-forward (gamma_d_dot + d/dt(gamma_d_dot / f5)).
  const double e_theta = theta_cmd - m.theta_rad;
  const double q_ff = r.gamma_d_dot_radps + r.gamma_d_ddot_radps2 / f5;
  const double q_cmd =
      q_ff + p.kp_theta_per_s * e_theta + p.ki_theta_per_s2 * state_.theta_integral_rad_s;

  // Inner loop: pitch-rate P around the trim elevator.
  const double e_q = q_cmd - m.q_radps;
  const double u_law = p.elevator_trim_rad + p.kq_s * e_q;

  std::uint32_t flags = 0u;
  const double limit = guard_.command_limit_rad();
  const bool u_high = u_law > limit;
  const bool u_low = u_law < -limit;
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    flags |= kTimeStepInvalid;
  } else {
    PidState next = state_;
    if (may_integrate(e_gamma, u_high || alpha_demand_unlimited > alpha_limit,
                      u_low || alpha_demand_unlimited < -alpha_limit)) {
      next.gamma_integral_rad_s = clamp_integral(state_.gamma_integral_rad_s + dt_s * e_gamma,
                                                 p.ki_gamma_per_s, alpha_limit);
    }
    if (may_integrate(e_theta, u_high, u_low)) {
      // Limit: the q demand that alone would saturate the elevator from trim.
      const double q_limit = p.kq_s > 0.0 ? limit / p.kq_s : limit;
      next.theta_integral_rad_s =
          clamp_integral(state_.theta_integral_rad_s + dt_s * e_theta, p.ki_theta_per_s2, q_limit);
    }
    if (std::isfinite(next.gamma_integral_rad_s) && std::isfinite(next.theta_integral_rad_s)) {
      state_ = next;
    } else {
      flags |= kStateNonFinite;
    }
  }

  const double u_rad = guard_.apply(u_law, flags);

  Diagnostics d;
  d.e1_rad = -e_gamma;  // gamma - gamma_d, as in the DSC laws
  d.alpha1_rad = theta_cmd;
  d.e2_rad = -e_theta;
  d.alpha2_radps = q_cmd;
  d.e3_radps = -e_q;
  d.u_unguarded_rad = u_law;
  d.u_rad = u_rad;
  d.guard_flags = flags;
  diagnostics_ = d;
  return u_rad;
}

}  // namespace hil::controller
