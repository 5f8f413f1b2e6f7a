#include "hil/controller/nussbaum.hpp"

#include <cmath>

namespace hil::controller {

double nussbaum(double zeta) {
  constexpr double kHalfPi = 1.57079632679489661923;
  return std::exp(zeta * zeta) * std::cos(kHalfPi * zeta);
}

}  // namespace hil::controller
