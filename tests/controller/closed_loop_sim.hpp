#pragma once

// A tiny closed-loop simulation for the controller tests: eq (1) of Lv et al. (2016) integrated
// by RK4 with the elevator held over each control period, written here so the controller tests
// do not depend on the plant library. Coefficients: the substitute transport aircraft of
// docs/plant.md, in the project's nose-up-positive elevator convention (f3 > 0).

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "hil/controller/controller.hpp"
#include "hil/controller/reference.hpp"

namespace hil::controller::testing {

struct PlantCoefficients {
  double f0 = -0.145;  // 1/s^2
  double f1 = -0.353;  // 1/s
  double f2 = -0.730;  // 1/s^2
  double f3 = 0.531;   // 1/s^2 per rad
  double f4 = 0.140;   // 1/s
  double f5 = 0.594;   // 1/s
  double f6 = -0.118;  // 1/s
};

struct SimSetup {
  PlantCoefficients plant;
  bool dead_zone = true;    // (48): delta = 1.2 (u -+ 0.35) outside +-0.35 rad
  bool disturbance = true;  // Section 5: d_w = 0.02 sin 2t, d_n = 0.05 cos t
  double dt_s = 1e-3;
  double duration_s = 20.0;
  double rms_from_s = 5.0;
  ReferenceParams reference;  // 3 deg sin(t)
};

struct SimResult {
  double rms_error_deg = std::numeric_limits<double>::quiet_NaN();  // gamma - gamma_d on [5, 20]
  double max_abs_error_deg = 0.0;                                   // on [5, 20]
  double max_abs_u_rad = 0.0;
  double max_abs_state = 0.0;  // max |gamma|, |theta|, |q| over the run
  bool command_always_finite = true;
  bool command_within_limit = true;
  bool plant_state_finite = true;
  int limited_steps = 0;
  int non_finite_command_steps = 0;
};

inline double dead_zone_48(double u_rad) {
  if (u_rad >= 0.35) return 1.2 * (u_rad - 0.35);
  if (u_rad <= -0.35) return 1.2 * (u_rad + 0.35);
  return 0.0;
}

using PlantState = std::array<double, 3>;  // gamma, theta, q

inline PlantState plant_derivative(const PlantCoefficients& c, const PlantState& x, double delta,
                                   double t_s, bool disturbance) {
  const double d_w = disturbance ? 0.02 * std::sin(2.0 * t_s) : 0.0;
  const double d_n = disturbance ? 0.05 * std::cos(t_s) : 0.0;
  const double gamma = x[0], theta = x[1], q = x[2];
  return {-c.f6 - c.f5 * gamma - c.f4 * std::cos(gamma) + c.f5 * theta + d_w, q,
          c.f0 + c.f1 * q + c.f2 * theta - c.f2 * gamma + c.f3 * delta + d_n};
}

inline SimResult simulate(Controller& controller, const SimSetup& setup, double command_limit_rad) {
  SimResult result;
  PlantState x{0.0, 0.0, 0.0};  // x(0) = 0 (Section 5)
  const int steps = static_cast<int>(std::lround(setup.duration_s / setup.dt_s));
  double sum_sq = 0.0;
  int count = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * setup.dt_s;
    Measurement m;
    m.t_s = t;
    m.gamma_rad = x[0];
    m.theta_rad = x[1];
    m.q_radps = x[2];
    m.reference = reference_at(setup.reference, t);
    const double u = controller.step(m, setup.dt_s);

    if (!std::isfinite(u)) result.command_always_finite = false;
    if (!(std::abs(u) <= command_limit_rad)) result.command_within_limit = false;
    if (controller.diagnostics().guard_flags & kCommandLimited) ++result.limited_steps;
    if (controller.diagnostics().guard_flags & kCommandNonFinite) ++result.non_finite_command_steps;
    result.max_abs_u_rad = std::max(result.max_abs_u_rad, std::abs(u));

    const double error_deg = (x[0] - m.reference.gamma_d_rad) * 180.0 / 3.14159265358979323846;
    if (t >= setup.rms_from_s) {
      sum_sq += error_deg * error_deg;
      ++count;
      result.max_abs_error_deg = std::max(result.max_abs_error_deg, std::abs(error_deg));
    }

    const double delta = setup.dead_zone ? dead_zone_48(u) : u;
    const double h = setup.dt_s;
    auto add = [](const PlantState& a, const PlantState& b, double s) {
      return PlantState{a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]};
    };
    const PlantState k1 = plant_derivative(setup.plant, x, delta, t, setup.disturbance);
    const PlantState k2 =
        plant_derivative(setup.plant, add(x, k1, h / 2), delta, t + h / 2, setup.disturbance);
    const PlantState k3 =
        plant_derivative(setup.plant, add(x, k2, h / 2), delta, t + h / 2, setup.disturbance);
    const PlantState k4 =
        plant_derivative(setup.plant, add(x, k3, h), delta, t + h, setup.disturbance);
    for (int i = 0; i < 3; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    for (double xi : x) {
      if (!std::isfinite(xi)) result.plant_state_finite = false;
      result.max_abs_state = std::max(result.max_abs_state, std::abs(xi));
    }
    if (!result.plant_state_finite) break;
  }
  result.rms_error_deg = count > 0 ? std::sqrt(sum_sq / count) : result.rms_error_deg;
  return result;
}

}  // namespace hil::controller::testing
