// The parameter table of the scenario loader (scenario_params.hpp): every key of a scenario file
// with its unit, range and description, in file units. real_params() is one long table of ~300
// lines on purpose: one row per key reads as the format's reference and is what
// `hil-sim --list-params` prints; split, it would hide the order the canonical text follows.
#include "scenario_params.hpp"

#include <charconv>
#include <cmath>

namespace hil::common::scenario_detail {

std::string format_real(double value) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".eEn") == std::string::npos) {
    text += ".0";  // TOML: keep it a float
  }
  return text;
}

std::string format_range(double lo, double hi) {
  auto bound = [](double v) {
    return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : format_real(v);
  };
  return "[" + bound(lo) + ", " + bound(hi) + "]";
}

#define HIL_REF(expr) [](Scenario& s) -> double& { return expr; }
#define HIL_IREF(expr) [](Scenario& s) -> int& { return expr; }

// One table of ~300 lines, on purpose: a row per key (key, unit, range, SI scale, field,
// description) is the format's reference, and its order is that of the canonical text's tables.
const std::vector<RealParam>& real_params() {
  static const std::vector<RealParam> table = {
      // [run]
      {"run.dt_s", "s", 1e-5, 0.1, 1, HIL_REF(s.run.dt_s), "control and plant step; t_k = k dt"},
      {"run.duration_s", "s", 1e-3, 1e5, 1, HIL_REF(s.run.duration_s), "simulated time"},
      {"run.eval_start_s", "s", 0, 1e5, 1, HIL_REF(s.run.eval_start_s), "metrics window start"},
      {"run.eval_end_s", "s", 0, 1e5, 1, HIL_REF(s.run.eval_end_s),
       "metrics window end (<= duration)"},
      // [watchdog]: inputs taken from a free-running rig (docs/rig-integration.md)
      {"watchdog.state_max_age_periods", "periods", 1, 1e6, 1,
       HIL_REF(s.watchdog.state_max_age_periods),
       "controller: a PlantState of a free-running plant older than this many dt is stale"},
      {"watchdog.command_max_age_periods", "periods", 1, 1e6, 1,
       HIL_REF(s.watchdog.command_max_age_periods),
       "actuator: the same for an ActuatorCommand of a free-running controller"},
      {"watchdog.output_max_age_periods", "periods", 1, 1e6, 1,
       HIL_REF(s.watchdog.output_max_age_periods),
       "plant: the same for an ActuatorOutput (a free-running actuator, or a free-running plant's "
       "input)"},
      {"watchdog.rig_silence_s", "s", 0.01, 3600, 1, HIL_REF(s.watchdog.rig_silence_s),
       "no new sample on a latest-sample input for this long: the run fails, naming the writer"},
      {"watchdog.stale_fraction_warn", "-", 0, 1, 1, HIL_REF(s.watchdog.stale_fraction_warn),
       "hil-run warns in its summary when a consumer's share of stale steps exceeds this"},
      // [safe_state]
      {"safe_state.neutral_deg", "deg", -90, 90, kDeg, HIL_REF(s.safe_state.neutral_rad),
       "the actuator's command at the end of a run when safe_state.hold_last is false"},
      // [aircraft]
      {"aircraft.mass_kg", "kg", 1, 1e7, 1, HIL_REF(s.aircraft.mass_kg), "m"},
      {"aircraft.pitch_inertia_kgm2", "kg m^2", 1, 1e10, 1, HIL_REF(s.aircraft.pitch_inertia_kgm2),
       "I_y"},
      {"aircraft.wing_area_m2", "m^2", 0.01, 1e4, 1, HIL_REF(s.aircraft.wing_area_m2), "S"},
      {"aircraft.mean_chord_m", "m", 0.01, 100, 1, HIL_REF(s.aircraft.mean_chord_m), "c_A"},
      {"aircraft.airspeed_mps", "m/s", 1, 400, 1, HIL_REF(s.aircraft.airspeed_mps),
       "V (held constant)"},
      {"aircraft.air_density_kgpm3", "kg/m^3", 0.01, 2, 1, HIL_REF(s.aircraft.air_density_kgpm3),
       "rho"},
      {"aircraft.thrust_n", "N", 0, 1e7, 1, HIL_REF(s.aircraft.thrust_n), "T (enters f5)"},
      {"aircraft.gravity_mps2", "m/s^2", 0.1, 100, 1, HIL_REF(s.aircraft.gravity_mps2), "g"},
      {"aircraft.cl0", "-", -5, 5, 1, HIL_REF(s.aircraft.cl0), "C_L0"},
      {"aircraft.cl_alpha_per_rad", "1/rad", -50, 50, 1, HIL_REF(s.aircraft.cl_alpha_per_rad),
       "C_L_alpha"},
      {"aircraft.cm0", "-", -5, 5, 1, HIL_REF(s.aircraft.cm0), "C_m0"},
      {"aircraft.cm_alpha_per_rad", "1/rad", -50, 50, 1, HIL_REF(s.aircraft.cm_alpha_per_rad),
       "C_m_alpha"},
      {"aircraft.cm_q_per_rad", "1/rad", -500, 500, 1, HIL_REF(s.aircraft.cm_q_per_rad),
       "C_m_q, non-dimensional (per rad of q c/(2V))"},
      {"aircraft.cm_delta_per_rad", "1/rad", -50, 50, 1, HIL_REF(s.aircraft.cm_delta_per_rad),
       "C_m_delta as published: per rad of trailing-edge-down elevator"},
      {"aircraft.cm_ih_per_rad", "1/rad", -50, 50, 1, HIL_REF(s.aircraft.cm_ih_per_rad),
       "C_m_ih as published: per rad of stabiliser incidence raising the tail's lift"},
      // [aircraft.stabiliser]
      {"aircraft.stabiliser.incidence_deg", "deg", -30, 30, kDeg,
       HIL_REF(s.aircraft.stabiliser_incidence_rad),
       "held stabiliser incidence i_h, nose-up positive (computed with trim = true)"},
      {"aircraft.stabiliser.min_deg", "deg", -30, 0, kDeg, HIL_REF(s.stabiliser.min_rad),
       "stabiliser travel, nose-down end"},
      {"aircraft.stabiliser.max_deg", "deg", 0, 30, kDeg, HIL_REF(s.stabiliser.max_rad),
       "stabiliser travel, nose-up end"},
      // [aircraft.scale]
      {"aircraft.scale.cl0", "-", 0, 10, 1, HIL_REF(s.aero_scale.cl0),
       "plant-only scale factor on C_L0"},
      {"aircraft.scale.cl_alpha", "-", 0, 10, 1, HIL_REF(s.aero_scale.cl_alpha),
       "scale on C_L_alpha"},
      {"aircraft.scale.cm0", "-", 0, 10, 1, HIL_REF(s.aero_scale.cm0), "scale on C_m0"},
      {"aircraft.scale.cm_alpha", "-", 0, 10, 1, HIL_REF(s.aero_scale.cm_alpha),
       "scale on C_m_alpha"},
      {"aircraft.scale.cm_q", "-", 0, 10, 1, HIL_REF(s.aero_scale.cm_q), "scale on C_m_q"},
      {"aircraft.scale.cm_delta", "-", 0, 10, 1, HIL_REF(s.aero_scale.cm_delta),
       "scale on C_m_delta"},
      {"aircraft.scale.thrust", "-", 0, 10, 1, HIL_REF(s.aero_scale.thrust), "scale on T"},
      // [cargo]: the extraction of an airdrop (docs/plant.md)
      {"cargo.mass_kg", "kg", 1, 1e6, 1, HIL_REF(s.cargo.cargo_mass_kg),
       "m_c, less than aircraft.mass_kg"},
      {"cargo.release_time_s", "s", 0, 1e5, 1, HIL_REF(s.cargo.release_time_s),
       "restraint released, the extraction force starts"},
      {"cargo.inflation_time_s", "s", 0, 60, 1, HIL_REF(s.cargo.inflation_time_s),
       "linear rise of the extraction force; 0: a step"},
      {"cargo.drag_area_m2", "m^2", 0, 1e4, 1, HIL_REF(s.cargo.drag_area_m2),
       "C_D S of the extraction parachute (force qbar C_D S)"},
      {"cargo.friction_coefficient", "-", 0, 1, 1, HIL_REF(s.cargo.friction_coefficient),
       "Coulomb friction of the platform on the floor"},
      {"cargo.travel_to_ramp_m", "m", 0.1, 200, 1, HIL_REF(s.cargo.travel_to_ramp_m),
       "from the cargo's start (at the centre of gravity) to the ramp edge"},
      {"cargo.floor_depth_below_cg_m", "m", -20, 20, 1, HIL_REF(s.cargo.floor_depth_below_cg_m),
       "cabin floor below the centre of gravity"},
      // [initial]
      {"initial.gamma_deg", "deg", -30, 30, kDeg, HIL_REF(s.initial.gamma_rad), "gamma(0)"},
      {"initial.theta_deg", "deg", -45, 45, kDeg, HIL_REF(s.initial.theta_rad),
       "theta(0) (ignored with trim)"},
      {"initial.q_degps", "deg/s", -60, 60, kDeg, HIL_REF(s.initial.q_radps),
       "q(0) (ignored with trim)"},
      // [reference]
      {"reference.amplitude_deg", "deg", 0, 30, kDeg, HIL_REF(s.reference.amplitude_rad),
       "gamma_d = bias + A sin(w t)"},
      {"reference.frequency_radps", "rad/s", 0, 100, 1, HIL_REF(s.reference.frequency_radps), "w"},
      {"reference.bias_deg", "deg", -30, 30, kDeg, HIL_REF(s.reference.bias_rad), "bias"},
      // [actuator.*]
      {"actuator.general_form.slope_mean", "-", 1e-3, 100, 1, HIL_REF(s.general_form.slope_mean),
       "eq. (2): k(t) = mean + amplitude sin(w t)"},
      {"actuator.general_form.slope_amplitude", "-", 0, 100, 1,
       HIL_REF(s.general_form.slope_amplitude), ""},
      {"actuator.general_form.slope_frequency_radps", "rad/s", 0, 1e4, 1,
       HIL_REF(s.general_form.slope_frequency_radps), ""},
      {"actuator.general_form.offset_amplitude_rad", "rad", -1, 1, 1,
       HIL_REF(s.general_form.offset_amplitude_rad), "eps(u) = a tanh(u / width)"},
      {"actuator.general_form.offset_width_rad", "rad", 1e-6, 10, 1,
       HIL_REF(s.general_form.offset_width_rad), ""},
      {"actuator.dead_zone.slope_right", "-", 1e-3, 100, 1, HIL_REF(s.dead_zone.slope_right),
       "eq. (3) k for u >= b_r"},
      {"actuator.dead_zone.slope_left", "-", 1e-3, 100, 1, HIL_REF(s.dead_zone.slope_left),
       "eq. (3) k for u <= -b_l"},
      {"actuator.dead_zone.break_right_rad", "rad", 0, 2, 1, HIL_REF(s.dead_zone.break_right_rad),
       "b_r > 0"},
      {"actuator.dead_zone.break_left_rad", "rad", 0, 2, 1, HIL_REF(s.dead_zone.break_left_rad),
       "b_l > 0 (breakpoint at -b_l)"},
      {"actuator.backlash.slope", "-", 1e-3, 100, 1, HIL_REF(s.backlash.slope), "eq. (5) k"},
      {"actuator.backlash.right_rad", "rad", 0, 1, 1, HIL_REF(s.backlash.right_rad), "B_r > 0"},
      {"actuator.backlash.left_rad", "rad", -1, 0, 1, HIL_REF(s.backlash.left_rad), "B_l < 0"},
      {"actuator.backlash.initial_output_rad", "rad", -1, 1, 1,
       HIL_REF(s.backlash.initial_output_rad), "delta(0)"},
      {"actuator.saturation.min_deg", "deg", -90, 0, kDeg, HIL_REF(s.saturation.min_rad),
       "lower deflection limit"},
      {"actuator.saturation.max_deg", "deg", 0, 90, kDeg, HIL_REF(s.saturation.max_rad),
       "upper deflection limit"},
      {"actuator.rate_limit.max_rate_degps", "deg/s", 0.1, 1e4, kDeg,
       HIL_REF(s.rate_limit.max_rate_radps), "|d delta/dt| limit"},
      {"actuator.rate_limit.initial_output_deg", "deg", -90, 90, kDeg,
       HIL_REF(s.rate_limit.initial_output_rad), ""},
      {"actuator.lag.time_constant_s", "s", 1e-5, 10, 1, HIL_REF(s.lag.time_constant_s),
       "first-order servo lag"},
      {"actuator.lag.initial_output_deg", "deg", -90, 90, kDeg, HIL_REF(s.lag.initial_output_rad),
       ""},
      // [controller.dsc]: eqs. (15)-(25)
      {"controller.dsc.k1", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.k1), "(15)"},
      {"controller.dsc.k2", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.k2), "(19)"},
      {"controller.dsc.k3", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.k3), "(23)"},
      {"controller.dsc.v1", "rad", 1e-9, 100, 1, HIL_REF(s.dsc.v1), "tanh width (15)"},
      {"controller.dsc.v2", "rad", 1e-9, 100, 1, HIL_REF(s.dsc.v2), "tanh width (19)"},
      {"controller.dsc.v3", "rad/s", 1e-9, 100, 1, HIL_REF(s.dsc.v3), "tanh width (23)"},
      {"controller.dsc.tau2", "s", 1e-5, 100, 1, HIL_REF(s.dsc.tau2), "filter (17)"},
      {"controller.dsc.tau3", "s", 1e-5, 100, 1, HIL_REF(s.dsc.tau3), "filter (21)"},
      {"controller.dsc.gamma1", "-", 0, 1e4, 1, HIL_REF(s.dsc.gamma1), "Gamma_1 = gamma1 I (16)"},
      {"controller.dsc.gamma2", "-", 0, 1e4, 1, HIL_REF(s.dsc.gamma2), "Gamma_2 (20)"},
      {"controller.dsc.gamma3", "-", 0, 1e4, 1, HIL_REF(s.dsc.gamma3), "Gamma_3 (25)"},
      {"controller.dsc.sigma1", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma1), "(16)"},
      {"controller.dsc.sigma2", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma2), "(16)"},
      {"controller.dsc.sigma3", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma3), "(20)"},
      {"controller.dsc.sigma4", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma4), "(20)"},
      {"controller.dsc.sigma5", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma5), "(25)"},
      {"controller.dsc.sigma6", "1/s", 0, 1e4, 1, HIL_REF(s.dsc.sigma6), "(25)"},
      {"controller.dsc.mu1", "-", 0, 1e4, 1, HIL_REF(s.dsc.mu1), "(16)"},
      {"controller.dsc.mu2", "-", 0, 1e4, 1, HIL_REF(s.dsc.mu2), "(20)"},
      {"controller.dsc.mu3", "-", 0, 1e4, 1, HIL_REF(s.dsc.mu3), "(25)"},
      {"controller.dsc.zeta0", "-", -10, 10, 1, HIL_REF(s.dsc.zeta0), "zeta(0) (24)"},
      {"controller.dsc.delta_hat_initial", "-", -100, 100, 1, HIL_REF(s.dsc.delta_hat_initial),
       "delta_hat_i(0)"},
      {"controller.dsc.f5_nominal_per_s", "1/s", 1e-6, 100, 1, HIL_REF(s.dsc.f5_nominal_per_s),
       "f5 used by (15); default: from the nominal aircraft"},
      {"controller.dsc.f3_nominal_per_s2", "1/s^2", -1e3, 1e3, 1, HIL_REF(s.dsc.f3_nominal_per_s2),
       "scheme 2's known f3; default: from the nominal aircraft"},
      {"controller.dsc.rbf_centre_min", "-", -100, 100, 1, HIL_REF(s.dsc.rbf.centre_min),
       "(47) grid"},
      {"controller.dsc.rbf_centre_max", "-", -100, 100, 1, HIL_REF(s.dsc.rbf.centre_max),
       "(47) grid"},
      {"controller.dsc.rbf_width", "-", 1e-6, 100, 1, HIL_REF(s.dsc.rbf.width), "(47) v_i"},
      {"controller.dsc.command_limit_deg", "deg", 0.1, 1e5, kDeg,
       HIL_REF(s.dsc.guard.command_limit_rad), "guard: |u| above this is clipped and flagged"},
      // [controller.pid]
      {"controller.pid.f5_nominal_per_s", "1/s", 1e-6, 100, 1, HIL_REF(s.pid.f5_nominal_per_s),
       "default: from the nominal aircraft"},
      {"controller.pid.elevator_trim_deg", "deg", -45, 45, kDeg, HIL_REF(s.pid.elevator_trim_rad),
       "feed-forward"},
      {"controller.pid.kp_gamma", "-", 0, 1e3, 1, HIL_REF(s.pid.kp_gamma), "outer loop"},
      {"controller.pid.ki_gamma_per_s", "1/s", 0, 1e3, 1, HIL_REF(s.pid.ki_gamma_per_s),
       "outer loop"},
      {"controller.pid.kp_theta_per_s", "1/s", 0, 1e3, 1, HIL_REF(s.pid.kp_theta_per_s),
       "pitch loop"},
      {"controller.pid.ki_theta_per_s2", "1/s^2", 0, 1e3, 1, HIL_REF(s.pid.ki_theta_per_s2),
       "pitch loop"},
      {"controller.pid.kq_s", "s", 0, 1e3, 1, HIL_REF(s.pid.kq_s), "pitch-rate loop"},
      {"controller.pid.alpha_command_limit_deg", "deg", 0.1, 45, kDeg,
       HIL_REF(s.pid.alpha_command_limit_rad), "|alpha demand| limit"},
      {"controller.pid.command_limit_deg", "deg", 0.1, 1e5, kDeg,
       HIL_REF(s.pid.guard.command_limit_rad), "guard and anti-windup limit"},
      // [controller.cfdsc]: the saturation-aware law (docs/controller.md, "cfdsc"); its DSC part
      // has the meaning of [controller.dsc], its own copy so both laws can be tuned in one file.
      {"controller.cfdsc.k1", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.k1), "(15)"},
      {"controller.cfdsc.k2", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.k2), "(19)"},
      {"controller.cfdsc.k3", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.k3), "(23)"},
      {"controller.cfdsc.v1", "rad", 1e-9, 100, 1, HIL_REF(s.cfdsc.dsc.v1), "tanh width (15)"},
      {"controller.cfdsc.v2", "rad", 1e-9, 100, 1, HIL_REF(s.cfdsc.dsc.v2), "tanh width (19)"},
      {"controller.cfdsc.v3", "rad/s", 1e-9, 100, 1, HIL_REF(s.cfdsc.dsc.v3), "tanh width (23)"},
      {"controller.cfdsc.tau2", "s", 1e-5, 100, 1, HIL_REF(s.cfdsc.dsc.tau2), "filter (17)"},
      {"controller.cfdsc.tau3", "s", 1e-5, 100, 1, HIL_REF(s.cfdsc.dsc.tau3), "filter (21)"},
      {"controller.cfdsc.gamma1", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.gamma1), "Gamma_1 (16)"},
      {"controller.cfdsc.gamma2", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.gamma2), "Gamma_2 (20)"},
      {"controller.cfdsc.gamma3", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.gamma3), "Gamma_3 (25)"},
      {"controller.cfdsc.sigma1", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma1), "(16)"},
      {"controller.cfdsc.sigma2", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma2), "(16)"},
      {"controller.cfdsc.sigma3", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma3), "(20)"},
      {"controller.cfdsc.sigma4", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma4), "(20)"},
      {"controller.cfdsc.sigma5", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma5), "(25)"},
      {"controller.cfdsc.sigma6", "1/s", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.sigma6), "(25)"},
      {"controller.cfdsc.mu1", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.mu1), "(16)"},
      {"controller.cfdsc.mu2", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.mu2), "(20)"},
      {"controller.cfdsc.mu3", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.dsc.mu3), "(25)"},
      {"controller.cfdsc.zeta0", "-", -10, 10, 1, HIL_REF(s.cfdsc.dsc.zeta0),
       "zeta(0) (24); unset: the root in (1, 2) of N(zeta0) = -1/f3_nominal"},
      {"controller.cfdsc.delta_hat_initial", "-", -100, 100, 1,
       HIL_REF(s.cfdsc.dsc.delta_hat_initial), "delta_hat_i(0)"},
      {"controller.cfdsc.f5_nominal_per_s", "1/s", 1e-6, 100, 1,
       HIL_REF(s.cfdsc.dsc.f5_nominal_per_s),
       "f5 of (15) and of the xi_1 filter; default: from the nominal aircraft"},
      {"controller.cfdsc.f3_nominal_per_s2", "1/s^2", -1e3, 1e3, 1,
       HIL_REF(s.cfdsc.dsc.f3_nominal_per_s2),
       "b3 of the xi_3 filter (pitch acceleration per rad of deflection); default: from the "
       "nominal aircraft"},
      {"controller.cfdsc.f0_nominal_radps2", "rad/s^2", -100, 100, 1,
       HIL_REF(s.cfdsc.f0_nominal_radps2),
       "f0 of F3 (use_nominal_model); default: from the nominal aircraft (with its stabiliser)"},
      {"controller.cfdsc.f1_nominal_per_s", "1/s", -100, 100, 1, HIL_REF(s.cfdsc.f1_nominal_per_s),
       "f1 of F3 (use_nominal_model); default: from the nominal aircraft"},
      {"controller.cfdsc.f2_nominal_per_s2", "1/s^2", -100, 100, 1,
       HIL_REF(s.cfdsc.f2_nominal_per_s2),
       "f2 of F3 (use_nominal_model); default: from the nominal aircraft"},
      {"controller.cfdsc.f4_nominal_per_s", "1/s", -100, 100, 1, HIL_REF(s.cfdsc.f4_nominal_per_s),
       "f4 of F1 (use_nominal_model); default: from the nominal aircraft"},
      {"controller.cfdsc.f6_nominal_radps", "rad/s", -100, 100, 1,
       HIL_REF(s.cfdsc.f6_nominal_radps),
       "f6 of F1 (use_nominal_model); default: from the nominal aircraft"},
      {"controller.cfdsc.rbf_centre_min", "-", -100, 100, 1, HIL_REF(s.cfdsc.dsc.rbf.centre_min),
       "(47) grid"},
      {"controller.cfdsc.rbf_centre_max", "-", -100, 100, 1, HIL_REF(s.cfdsc.dsc.rbf.centre_max),
       "(47) grid"},
      {"controller.cfdsc.rbf_width", "-", 1e-6, 100, 1, HIL_REF(s.cfdsc.dsc.rbf.width), "(47) v_i"},
      {"controller.cfdsc.command_limit_deg", "deg", 0.1, 1e5, kDeg,
       HIL_REF(s.cfdsc.dsc.guard.command_limit_rad),
       "guard: |u| above this is clipped and flagged"},
      {"controller.cfdsc.delta_min_deg", "deg", -90, 0, kDeg, HIL_REF(s.cfdsc.delta_min_rad),
       "command filter: lowest deflection demand; default: actuator.saturation.min_deg if the "
       "chain has a saturation, else -90"},
      {"controller.cfdsc.delta_max_deg", "deg", 0, 90, kDeg, HIL_REF(s.cfdsc.delta_max_rad),
       "command filter: highest deflection demand; default: actuator.saturation.max_deg if the "
       "chain has a saturation, else 90"},
      {"controller.cfdsc.delta_rate_max_degps", "deg/s", 0.1, 1e4, kDeg,
       HIL_REF(s.cfdsc.delta_rate_max_radps),
       "command filter: |rate| of the deflection demand; default: actuator.rate_limit if in the "
       "chain, else 1e4"},
      {"controller.cfdsc.delta_trim_deg", "deg", -45, 45, kDeg, HIL_REF(s.cfdsc.delta_trim_rad),
       "feed-forward added to N(zeta) s without use_nominal_model; default: the nominal "
       "aircraft's trim deflection at initial.gamma_deg"},
      {"controller.cfdsc.q_command_limit_degps", "deg/s", 0.01, 1e5, kDeg,
       HIL_REF(s.cfdsc.q_command_limit_radps),
       "magnitude limit of the pitch-rate command alpha_2 before (21); drives xi_2"},
      {"controller.cfdsc.zeta_gain", "-", 0, 1e4, 1, HIL_REF(s.cfdsc.zeta_gain),
       "gain of (24), 1: the paper's"},
      {"controller.cfdsc.zeta_min", "-", -10, 10, 1, HIL_REF(s.cfdsc.zeta_min),
       "projection of zeta: lowest value"},
      {"controller.cfdsc.zeta_max", "-", -10, 10, 1, HIL_REF(s.cfdsc.zeta_max),
       "projection of zeta: highest value"},
      {"controller.cfdsc.lag_time_constant_s", "s", 0, 10, 1, HIL_REF(s.cfdsc.lag_time_constant_s),
       "servo lag the demand's lead cancels, 0: no lead; default: actuator.lag if in the chain, "
       "else 0"},
      {"controller.cfdsc.lead_time_constant_s", "s", 1e-4, 10, 1,
       HIL_REF(s.cfdsc.lead_time_constant_s),
       "time constant the lead leaves in place of the servo lag"},
      {"controller.cfdsc.dob_gamma_bandwidth_per_s", "1/s", 0.01, 1e3, 1,
       HIL_REF(s.cfdsc.dob_gamma_bandwidth_per_s),
       "bandwidth l of the gamma disturbance observer (with dob_gamma)"},
      {"controller.cfdsc.dob_gamma_limit_degps", "deg/s", 1e-3, 1e3, kDeg,
       HIL_REF(s.cfdsc.dob_gamma_limit_radps),
       "bound on the observer's estimate |d1_hat| (with dob_gamma)"},
      {"controller.cfdsc.dob_q_bandwidth_per_s", "1/s", 0.01, 1e3, 1,
       HIL_REF(s.cfdsc.dob_q_bandwidth_per_s),
       "bandwidth l of the q disturbance observer (with dob_q)"},
      {"controller.cfdsc.dob_q_limit_degps2", "deg/s^2", 1e-3, 1e4, kDeg,
       HIL_REF(s.cfdsc.dob_q_limit_radps2),
       "bound on the q observer's estimate |d3_hat| (with dob_q)"},
      {"controller.cfdsc.dead_zone_slope_right", "-", 1e-3, 100, 1,
       HIL_REF(s.cfdsc.dead_zone_slope_right),
       "dead-zone inverse m_r; default: actuator.dead_zone.slope_right"},
      {"controller.cfdsc.dead_zone_slope_left", "-", 1e-3, 100, 1,
       HIL_REF(s.cfdsc.dead_zone_slope_left),
       "dead-zone inverse m_l; default: actuator.dead_zone.slope_left"},
      {"controller.cfdsc.dead_zone_break_right_rad", "rad", 0, 2, 1,
       HIL_REF(s.cfdsc.dead_zone_break_right_rad),
       "dead-zone inverse b_r; default: actuator.dead_zone.break_right_rad"},
      {"controller.cfdsc.dead_zone_break_left_rad", "rad", 0, 2, 1,
       HIL_REF(s.cfdsc.dead_zone_break_left_rad),
       "dead-zone inverse b_l; default: actuator.dead_zone.break_left_rad"},
      {"controller.cfdsc.backlash_slope", "-", 1e-3, 100, 1, HIL_REF(s.cfdsc.backlash_slope),
       "backlash inverse k; default: actuator.backlash.slope"},
      {"controller.cfdsc.backlash_right_rad", "rad", 0, 1, 1, HIL_REF(s.cfdsc.backlash_right_rad),
       "backlash inverse B_r; default: actuator.backlash.right_rad"},
      {"controller.cfdsc.backlash_left_rad", "rad", -1, 0, 1, HIL_REF(s.cfdsc.backlash_left_rad),
       "backlash inverse B_l; default: actuator.backlash.left_rad"},
      {"controller.cfdsc.backlash_initial_output_rad", "rad", -1, 1, 1,
       HIL_REF(s.cfdsc.backlash_initial_output_rad),
       "the inverse's model of delta(0); default: actuator.backlash.initial_output_rad"},
  };
  return table;
}

const std::vector<IntParam>& int_params() {
  static const std::vector<IntParam> table = {
      {"run.rk4_substeps", 1, 1000, HIL_IREF(s.run.rk4_substeps), "plant RK4 sub-steps per step"},
      {"run.command_delay_steps", 0, 1000, HIL_IREF(s.run.command_delay_steps),
       "link delay controller -> actuator"},
      {"run.output_delay_steps", 0, 1000, HIL_IREF(s.run.output_delay_steps),
       "link delay actuator -> plant"},
      {"controller.dsc.rbf_points_per_axis", 1, 9, HIL_IREF(s.dsc.rbf.points_per_axis),
       "(47): nodes per input axis; 3 gives the paper's 27 for 3 inputs"},
      {"controller.cfdsc.rbf_points_per_axis", 1, 9, HIL_IREF(s.cfdsc.dsc.rbf.points_per_axis),
       "(47): nodes per input axis"},
  };
  return table;
}

const std::vector<BoolParam>& bool_params() {
  static const std::vector<BoolParam> table = {
      {"safe_state.hold_last", [](Scenario& s) -> bool& { return s.safe_state.hold_last; },
       "at the end of a run (stop, abort, lost clock or peer) the actuator holds its last delta; "
       "false (the default): it goes to safe_state.neutral_deg"},
      {"cargo.enabled", [](Scenario& s) -> bool& { return s.cargo_enabled; },
       "extract the cargo described by [cargo] (docs/plant.md)"},
      {"aircraft.stabiliser.trim", [](Scenario& s) -> bool& { return s.stabiliser.trim; },
       "set the stabiliser incidence so that the aircraft trims at initial.gamma_deg with the "
       "elevator at zero"},
      {"initial.trim", [](Scenario& s) -> bool& { return s.initial_trim; },
       "start from the trim at initial.gamma_deg (theta, q from trim)"},
      {"controller.dsc.freeze_zeta_while_limited",
       [](Scenario& s) -> bool& { return s.dsc.freeze_zeta_while_limited; },
       "hold zeta on steps the command guard clips (not in the paper)"},
      {"controller.cfdsc.freeze_zeta_while_limited",
       [](Scenario& s) -> bool& { return s.cfdsc.freeze_zeta_while_limited; },
       "hold zeta on steps the command filter limits the deflection demand"},
      {"controller.cfdsc.use_nominal_model",
       [](Scenario& s) -> bool& { return s.cfdsc.use_nominal_model; },
       "the nominal model's terms F1, F3 of eq (1) in (15), (23); false: the paper's (15), (23)"},
      {"controller.cfdsc.cross_terms", [](Scenario& s) -> bool& { return s.cfdsc.cross_terms; },
       "backstepping cross terms -f5 ebar1 in (19), +ebar2 in (23) (Farrell et al. 2009)"},
      {"controller.cfdsc.dob_gamma", [](Scenario& s) -> bool& { return s.cfdsc.dob_gamma; },
       "disturbance observer of the gamma equation, its estimate fed forward in (15)"},
      {"controller.cfdsc.dob_q", [](Scenario& s) -> bool& { return s.cfdsc.dob_q; },
       "disturbance observer of the q equation, its estimate fed forward in (23)"},
  };
  return table;
}
#undef HIL_REF
#undef HIL_IREF

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    out += (out.empty() ? "" : ", ") + n;
  }
  return out;
}

}  // namespace hil::common::scenario_detail
