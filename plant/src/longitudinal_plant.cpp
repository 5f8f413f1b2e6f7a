#include "hil/plant/longitudinal_plant.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace hil::plant {
namespace {

// x + h k, component-wise; written out so the operation order (and so the bits) is fixed.
State axpy(const State& x, double h, const State& k) {
  return {x.gamma_rad + h * k.gamma_rad, x.theta_rad + h * k.theta_rad, x.q_radps + h * k.q_radps};
}

}  // namespace

LongitudinalPlant::LongitudinalPlant(const Coefficients& coefficients, Disturbance d_w,
                                     Disturbance d_n, const State& x0, int rk4_substeps)
    : coefficients_(coefficients),
      d_w_(std::move(d_w)),
      d_n_(std::move(d_n)),
      state_(x0),
      rk4_substeps_(rk4_substeps) {
  if (rk4_substeps < 1) {
    throw std::invalid_argument("LongitudinalPlant: rk4_substeps must be >= 1, got " +
                                std::to_string(rk4_substeps));
  }
}

State LongitudinalPlant::derivative(double t_s, const State& x, double delta_rad) const {
  const Coefficients& f = coefficients_;
  State dx;
  dx.gamma_rad = -f.f6 - f.f5 * x.gamma_rad - f.f4 * std::cos(x.gamma_rad) + f.f5 * x.theta_rad +
                 d_w_.value(t_s);
  dx.theta_rad = x.q_radps;
  dx.q_radps = f.f0 + f.f1 * x.q_radps + f.f2 * x.theta_rad - f.f2 * x.gamma_rad +
               f.f3 * delta_rad + d_n_.value(t_s);
  return dx;
}

void LongitudinalPlant::step(double t_s, double dt_s, double delta_rad) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("LongitudinalPlant::step: dt_s must be finite and >= 0");
  }
  if (dt_s == 0.0) return;
  const double h = dt_s / rk4_substeps_;
  State x = state_;
  for (int i = 0; i < rk4_substeps_; ++i) {
    // Sub-step start computed from t_s, not accumulated, so it does not drift with i.
    const double t = t_s + i * h;
    const State k1 = derivative(t, x, delta_rad);
    const State k2 = derivative(t + 0.5 * h, axpy(x, 0.5 * h, k1), delta_rad);
    const State k3 = derivative(t + 0.5 * h, axpy(x, 0.5 * h, k2), delta_rad);
    const State k4 = derivative(t + h, axpy(x, h, k3), delta_rad);
    const double w = h / 6.0;
    x.gamma_rad += w * (k1.gamma_rad + 2.0 * k2.gamma_rad + 2.0 * k3.gamma_rad + k4.gamma_rad);
    x.theta_rad += w * (k1.theta_rad + 2.0 * k2.theta_rad + 2.0 * k3.theta_rad + k4.theta_rad);
    x.q_radps += w * (k1.q_radps + 2.0 * k2.q_radps + 2.0 * k3.q_radps + k4.q_radps);
  }
  state_ = x;
}

}  // namespace hil::plant
