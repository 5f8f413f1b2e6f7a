// The scenario's factories: the cores (plant, actuator chain, controller) configured as a loaded
// scenario says, and the quantities derived from it (coefficients, x(0), step count).
#include <cmath>

#include "hil/scenario/scenario.hpp"
#include "scenario_params.hpp"

namespace hil::common {

using scenario_detail::kDeg;

std::int64_t Scenario::dt_ns() const {
  return static_cast<std::int64_t>(std::llround(run.dt_s * 1e9));
}

std::uint64_t Scenario::steps() const {
  return static_cast<std::uint64_t>(std::llround(run.duration_s / run.dt_s));
}

plant::Coefficients true_coefficients(const Scenario& scenario) {
  return plant::compute_coefficients(scenario.aircraft, scenario.aero_scale);
}

controller::CfdscParams scenario_cfdsc_defaults() {
  // Tuned on the trimmed Examples 9 and 10 and checked in a calm hold (docs/controller.md, "cfdsc",
  // "The calm-air limit cycle"): 0.083 deg RMS there, within 0.073-0.094 deg for any one of k1..k3
  // at +-20 % or Cm_delta, Cm_alpha, CL_alpha, Cm_q at +-10 %. k3 = 25 tracked the sine almost as
  // well but fell into a rate-limited +-24 deg limit cycle holding a constant gamma.
  controller::CfdscParams c;
  c.dsc.k1 = 0.8;
  c.dsc.k2 = 1.25;
  c.dsc.k3 = 3.0;
  c.dsc.tau2 = 0.01;
  c.dsc.tau3 = 0.01;
  c.dsc.zeta0 = 1.25;  // replaced at load by N(zeta0) = -1/f3_nominal when the file does not set it
  c.zeta_min = 1.1;
  c.zeta_max = 2.0;
  c.q_command_limit_radps = 15.0 * kDeg;
  c.dob_gamma = true;
  c.dob_gamma_bandwidth_per_s = 30.0;
  c.dob_q = true;
  c.dob_q_bandwidth_per_s = 2.0;
  return c;
}

plant::Coefficients nominal_coefficients(const Scenario& scenario) {
  return plant::compute_coefficients(scenario.aircraft);
}

plant::State initial_state(const Scenario& scenario) {
  plant::State x0 = scenario.initial;
  if (scenario.initial_trim) {
    const plant::Trim t = plant::trim(true_coefficients(scenario), x0.gamma_rad);
    x0.theta_rad = t.theta_rad;
    x0.q_radps = 0.0;
  }
  return x0;
}

plant::LongitudinalPlant make_plant(const Scenario& scenario) {
  plant::LongitudinalPlant plant(true_coefficients(scenario), plant::Disturbance(scenario.d_w),
                                 plant::Disturbance(scenario.d_n), initial_state(scenario),
                                 scenario.run.rk4_substeps);
  if (scenario.cargo_enabled) {
    plant.set_cargo_extraction(plant::CargoExtraction(scenario.cargo, scenario.aircraft));
  }
  return plant;
}

actuator::Chain make_actuator(const Scenario& scenario) {
  actuator::Chain chain;
  for (const auto& stage : scenario.actuator_chain) {
    if (stage == "general_form") {
      chain.add(std::make_unique<actuator::GeneralForm>(scenario.general_form));
    } else if (stage == "dead_zone") {
      chain.add(std::make_unique<actuator::DeadZone>(scenario.dead_zone));
    } else if (stage == "backlash") {
      chain.add(std::make_unique<actuator::Backlash>(scenario.backlash));
    } else if (stage == "saturation") {
      chain.add(std::make_unique<actuator::Saturation>(scenario.saturation));
    } else if (stage == "rate_limit") {
      chain.add(std::make_unique<actuator::RateLimit>(scenario.rate_limit));
    } else if (stage == "lag") {
      chain.add(std::make_unique<actuator::FirstOrderLag>(scenario.lag));
    }
  }
  return chain;
}

std::unique_ptr<controller::Controller> make_controller(const Scenario& scenario) {
  return controller::make_controller(scenario.law, scenario.dsc, scenario.pid, scenario.cfdsc);
}

}  // namespace hil::common
