#pragma once

namespace hil::plant {

// x = [x1, x2, x3] = [gamma, theta, q] of Lv et al. (2016) eq (8). The angle of attack is
// alpha = theta - gamma (rad). When a State holds a time derivative (LongitudinalPlant::derivative)
// the members are rad/s, rad/s and rad/s^2 respectively.
struct State {
  double gamma_rad = 0;  // flight-path angle
  double theta_rad = 0;  // pitch attitude
  double q_radps = 0;    // pitch rate
};

}  // namespace hil::plant
