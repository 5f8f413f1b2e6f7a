#include "hil/controller/guard.hpp"

#include <cmath>
#include <stdexcept>

#include "hil/controller/controller.hpp"

namespace hil::controller {

CommandGuard::CommandGuard(const GuardParams& params) : limit_rad_(params.command_limit_rad) {
  if (!(limit_rad_ > 0.0) || !std::isfinite(limit_rad_)) {
    throw std::invalid_argument("CommandGuard: command_limit_rad must be finite and > 0");
  }
}

double CommandGuard::apply(double u_rad, std::uint32_t& flags) {
  if (!std::isfinite(u_rad)) {
    // A NaN/Inf command is never sent; holding the last command is the least surprising value
    // for the actuator (0 before the first step).
    flags |= kCommandNonFinite;
    return last_command_rad_;
  }
  double guarded_rad = u_rad;
  if (guarded_rad > limit_rad_) {
    guarded_rad = limit_rad_;
    flags |= kCommandLimited;
  } else if (guarded_rad < -limit_rad_) {
    guarded_rad = -limit_rad_;
    flags |= kCommandLimited;
  }
  last_command_rad_ = guarded_rad;
  return guarded_rad;
}

}  // namespace hil::controller
