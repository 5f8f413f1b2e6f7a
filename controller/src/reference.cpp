#include "hil/controller/reference.hpp"

#include <cmath>

namespace hil::controller {

ReferenceSample reference_at(const ReferenceParams& params, double t_s) {
  const double phase_rad = params.frequency_radps * t_s;
  const double sin_phase = std::sin(phase_rad);
  const double cos_phase = std::cos(phase_rad);
  const double w = params.frequency_radps;
  ReferenceSample sample;
  sample.gamma_d_rad = params.bias_rad + params.amplitude_rad * sin_phase;
  sample.gamma_d_dot_radps = params.amplitude_rad * w * cos_phase;
  sample.gamma_d_ddot_radps2 = -params.amplitude_rad * w * w * sin_phase;
  return sample;
}

}  // namespace hil::controller
