// The documentation of the scenario format: the parameter table as rows (defaults as the loader
// computes them) and as the Markdown table of docs/scenario-format.md (`hil-sim --list-params`).
#include <sstream>

#include "hil/scenario/scenario.hpp"
#include "scenario_params.hpp"

namespace hil::common {

using namespace scenario_detail;

std::vector<ParameterInfo> parameter_table() {
  Scenario defaults;
  {
    // Nominal-model defaults as the loader computes them.
    const plant::Coefficients nominal = nominal_coefficients(defaults);
    defaults.dsc.f5_nominal_per_s = nominal.f5;
    defaults.dsc.f3_nominal_per_s2 = nominal.f3;
    defaults.pid.f5_nominal_per_s = nominal.f5;
    defaults.cfdsc.dsc.f5_nominal_per_s = nominal.f5;
    defaults.cfdsc.dsc.f3_nominal_per_s2 = nominal.f3;
    defaults.cfdsc.f0_nominal_radps2 = nominal.f0;
    defaults.cfdsc.f1_nominal_per_s = nominal.f1;
    defaults.cfdsc.f2_nominal_per_s2 = nominal.f2;
    defaults.cfdsc.f4_nominal_per_s = nominal.f4;
    defaults.cfdsc.f6_nominal_radps = nominal.f6;
    // The default scenario has no actuator chain: no limits and no inverse (see the descriptions).
    defaults.cfdsc.delta_trim_rad = plant::trim(nominal, defaults.initial.gamma_rad).delta_rad;
    defaults.cfdsc.delta_min_rad = -90.0 * kDeg;
    defaults.cfdsc.delta_max_rad = 90.0 * kDeg;
    defaults.cfdsc.delta_rate_max_radps = 1e4 * kDeg;
  }
  std::vector<ParameterInfo> rows;
  rows.push_back({"name", "-", "string", "\"unnamed\"", "1-63 characters", "scenario name"});
  rows.push_back({"description", "-", "string", "\"\"", "", "free text"});
  for (const auto& p : int_params()) {
    rows.push_back({p.key, "-", "integer", std::to_string(p.ref(defaults)),
                    "[" + std::to_string(p.min) + ", " + std::to_string(p.max) + "]",
                    p.description});
  }
  for (const auto& p : real_params()) {
    rows.push_back({p.key, p.unit, "real", format_real(p.ref(defaults) / p.scale),
                    format_range(p.min, p.max), p.description});
  }
  rows.push_back({"aircraft.preset", "-", "string", "\"stevens-medium-transport\"",
                  "stevens-medium-transport", "base data set; keys in [aircraft] override it"});
  rows.push_back({"aircraft.elevator_sign", "-", "string", "\"nose-up-positive\"",
                  join(kElevatorSigns), "sign convention of delta (docs/conventions.md)"});
  for (const auto& p : bool_params()) {
    rows.push_back(
        {p.key, "-", "bool", p.ref(defaults) ? "true" : "false", "true, false", p.description});
  }
  rows.push_back({"actuator.chain", "-", "string list", "[]", join(kStageNames),
                  "stages in order; [] is delta = u"});
  rows.push_back({"controller.law", "-", "string", "\"scheme1\"", join(kLaws), "control law"});
  rows.push_back({"controller.cfdsc.inverse", "-", "string", "\"none\"", join(kInverses),
                  "actuator inverse between cfdsc's deflection demand and its command; default: "
                  "the chain's dead_zone or backlash stage, else none"});
  for (const char* channel : {"disturbance.d_w", "disturbance.d_n"}) {
    rows.push_back(
        {std::string(channel), "-", "table list", "[]", "", "sum of components ([[...]] tables)"});
    rows.push_back({std::string(channel) + "[].kind", "-", "string", "(required)",
                    join(kDisturbanceKinds), ""});
    for (const auto& k : kDisturbanceReals) {
      const std::string unit =
          std::string(k.key) == "amplitude"
              ? (std::string(channel) == "disturbance.d_w" ? "rad/s" : "rad/s^2")
          : std::string(k.key) == "frequency_radps" ? "rad/s"
          : std::string(k.key) == "phase_rad"       ? "rad"
          : std::string(k.key) == "start_time_s"    ? "s"
                                                    : "Hz";
      plant::DisturbanceComponent d;
      const double def = std::string(k.key) == "amplitude"         ? d.amplitude
                         : std::string(k.key) == "frequency_radps" ? d.frequency_radps
                         : std::string(k.key) == "phase_rad"       ? d.phase_rad
                         : std::string(k.key) == "start_time_s"    ? d.start_time_s
                                                                   : d.bandwidth_hz;
      rows.push_back({std::string(channel) + "[]." + k.key, unit, "real", format_real(def),
                      format_range(k.min, k.max), k.description});
    }
    rows.push_back({std::string(channel) + "[].seed", "-", "integer", "1", "[0, 2^63-1]", "noise"});
    rows.push_back(
        {std::string(channel) + "[].noise_components", "-", "integer", "64", "[1, 4096]", "noise"});
  }
  return rows;
}

std::string parameter_table_markdown() {
  std::ostringstream out;
  out << "| key | unit | type | default | range | description |\n|---|---|---|---|---|---|\n";
  for (const auto& row : parameter_table()) {
    out << "| `" << row.key << "` | " << row.unit << " | " << row.type << " | " << row.default_value
        << " | " << row.range << " | " << row.description << " |\n";
  }
  return out.str();
}

}  // namespace hil::common
