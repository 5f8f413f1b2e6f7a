// Scenario files: one TOML file describes a run (docs/scenario-format.md).
//
// The include every caller uses. Its parts, one .cpp each in common/src: the parameter table
// (scenario_params.cpp), the reader (scenario_reader.cpp) and the loader of files, bases and --set
// (scenario_load.cpp), the canonical writer and digest (scenario_canonical.cpp, and
// scenario_difference.cpp to compare two canonical texts), the format documentation
// (scenario_doc.cpp) and the core factories (scenario_factories.cpp).
//
// Every numeric parameter has a unit (in its key's suffix), a default and a checked range, listed
// in one table (parameter_table()) that also generates the format documentation (`hil-sim
// --list-params`). A malformed file, an unknown key, a wrong type or an out-of-range value raises
// ScenarioError naming the file, line and key; executables turn it into exit status 2.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/actuator/chain.hpp"
#include "hil/actuator/stages.hpp"
#include "hil/controller/cfdsc.hpp"
#include "hil/controller/controller.hpp"
#include "hil/controller/dsc.hpp"
#include "hil/controller/factory.hpp"
#include "hil/controller/pid.hpp"
#include "hil/controller/reference.hpp"
#include "hil/plant/aircraft_data.hpp"
#include "hil/plant/cargo.hpp"
#include "hil/plant/coefficients.hpp"
#include "hil/plant/disturbance.hpp"
#include "hil/plant/longitudinal_plant.hpp"
#include "hil/plant/state.hpp"
#include "hil/plant/trim.hpp"

namespace hil::common {

// How the run is stepped: all times are integer nanoseconds on the wire (docs/conventions.md: t_k =
// k * dt).
struct RunSettings {
  double dt_s = 0.001;        // step length
  double duration_s = 20.0;   // simulated time; steps = round(duration / dt)
  double eval_start_s = 5.0;  // metrics window [eval_start, eval_end]
  double eval_end_s = 20.0;
  int rk4_substeps = 1;         // plant RK4 sub-steps per control step
  int command_delay_steps = 0;  // link delay controller -> actuator, in steps
  int output_delay_steps = 0;   // link delay actuator -> plant, in steps
};

// Watchdogs on the inputs a participant takes from a free-running rig (latest-sample links,
// docs/rig-integration.md). In the barrier an input cannot be stale: the step waits for it, and the
// clock's step timeout and heartbeats judge the wait.
struct WatchdogSettings {
  double state_max_age_periods = 5;  // PlantState from a free-running plant, at the controller
  double command_max_age_periods =
      5;  // ActuatorCommand from a free-running controller, at the actuator
  double output_max_age_periods = 5;  // ActuatorOutput at the plant (a free-running actuator, or
                                      // the barrier's actuator feeding a free-running plant)
  double rig_silence_s = 0.5;         // no new sample from a rig for this long: the run fails
  double stale_fraction_warn = 0.01;  // hil-run's summary warns above this share of stale steps
};

// What the actuator side commands when a run ends, however it ends (stop, abort, lost clock, lost
// peer): a neutral elevator (the default), or the last delta held. Neutral by default: at the end
// of Example 9 the last delta is 44.7 deg (the controller sits at its guard limit on most steps),
// and holding it would leave a rig's surface near full deflection.
struct SafeStateSettings {
  bool hold_last = false;    // true: hold the last delta; false: go to neutral_rad
  double neutral_rad = 0.0;  // the neutral elevator
};

// The trimmable horizontal stabiliser (docs/plant.md). Its incidence is
// Scenario::aircraft.stabiliser_incidence_rad, held for the whole run.
struct StabiliserSettings {
  // true: the incidence is computed at load so that the plant trims at initial.gamma with the
  // elevator at zero (plant::stabiliser_trim_incidence); false: the incidence in the file (0 by
  // default: no stabiliser trim, the paper's plant).
  bool trim = false;
  // Travel in the nose-up-positive convention: an A320-class trimmable stabiliser moves 13.5 deg
  // nose up and 4 deg nose down. An incidence outside is a scenario error.
  double min_rad = -4.0 * 3.14159265358979323846 / 180.0;
  double max_rad = 13.5 * 3.14159265358979323846 / 180.0;
};

// The loader's defaults for [controller.cfdsc]: the gains, filters, pitch-rate limit, zeta range
// and observers tuned on the trimmed Examples 9 and 10 with the realistic servo
// (docs/controller.md, "cfdsc"). The class CfdscParams keeps the paper's Section 5 gains and the
// observers off (its unit tests rely on that); with those a scenario's cfdsc does not track on a
// servo with limits.
controller::CfdscParams scenario_cfdsc_defaults();

struct Scenario {
  std::string source_file;  // path it was loaded from ("" if built in code)
  std::string name = "unnamed";
  std::string description;

  RunSettings run;
  WatchdogSettings watchdog;
  SafeStateSettings safe_state;

  plant::AircraftData aircraft = plant::stevens_medium_transport();
  plant::AeroScale aero_scale;  // applied to the plant only: the controller keeps the nominal model
  StabiliserSettings stabiliser;
  // [cargo]: a cargo extraction (docs/plant.md, "Cargo extraction"); off by default.
  bool cargo_enabled = false;
  plant::CargoExtractionParams cargo;
  plant::State initial;  // x(0)
  bool initial_trim =
      false;  // true: x(0) is the trim at initial.gamma, delta(0) the trim deflection

  std::vector<plant::DisturbanceComponent> d_w;  // rad/s on gamma-dot, eq. (1)
  std::vector<plant::DisturbanceComponent> d_n;  // rad/s^2 on q-dot, eq. (1)

  controller::ReferenceParams reference;

  // Actuator chain in order, names from {general_form, dead_zone, backlash, saturation, rate_limit,
  // lag}; empty: delta = u.
  std::vector<std::string> actuator_chain;
  actuator::GeneralFormParams general_form;
  actuator::DeadZoneParams dead_zone;
  actuator::BacklashParams backlash;
  actuator::SaturationParams saturation;
  actuator::RateLimitParams rate_limit;
  actuator::LagParams lag;

  std::string law = "scheme1";  // scheme1 | scheme2 | pid | cfdsc
  controller::DscParams dsc;
  controller::PidParams pid;
  // The saturation-aware law's own parameters ([controller.cfdsc]; its DSC part in cfdsc.dsc). Its
  // actuator limits, inverse and trim feed-forward default to the scenario's chain and nominal
  // model, zeta0 to N(zeta0) = -1/f3_nominal; the gains and observers to scenario_cfdsc_defaults().
  controller::CfdscParams cfdsc = scenario_cfdsc_defaults();

  std::int64_t dt_ns() const;
  std::uint64_t steps() const;
};

// Thrown for every problem with a scenario file. what() reads "FILE:LINE: key 'KEY': MESSAGE".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, int line, std::string key, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 0 if unknown
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

// Loads and checks a scenario file. Controller nominal model values (dsc.f5_nominal_per_s,
// dsc.f3_nominal_per_s2, pid.f5_nominal_per_s, the same and the trim deflection of cfdsc) that the
// file does not set are computed from the aircraft data without aero_scale: the controller knows
// the nominal aircraft, not the true one. cfdsc's actuator limits and inverse that the file does
// not set are those of the scenario's actuator chain.
//
// A file may name `base = "other.toml"` (relative to itself): the base is loaded first and this
// file's keys override it, table by table. `overrides` are KEY=VALUE assignments applied last
// (hil-sim --set), e.g. "controller.law=pid" or "controller.dsc.k1=20".
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});
Scenario parse_scenario(const std::string& toml_text, const std::string& source_name);

// The canonical text of a scenario: every key explicit, in table order, numbers round-trippable.
// parse_scenario(to_toml(s)) gives back s exactly.
std::string to_toml(const Scenario& scenario);
// FNV-1a 64 of to_toml(), as 16 hex digits: two processes agree on a run iff their digests do.
std::string scenario_digest(const Scenario& scenario);
// The first difference between two canonical texts (to_toml), as "key: mine X, run Y" ("" if
// equal): what a node that refuses a run's scenario says (the Fast DDS nodes and the Cyclone
// plant).
std::string describe_scenario_difference(const std::string& mine, const std::string& run);

// One row of the parameter table (units, defaults and ranges are in the file's units).
struct ParameterInfo {
  std::string key;   // dotted path, e.g. "controller.dsc.k1"
  std::string unit;  // e.g. "1/s", "rad", "deg/s", "-"
  std::string type;  // "real", "integer", "bool", "string", "string list", "table list"
  std::string default_value;
  std::string range;  // e.g. "[0, 1000]" or the allowed names
  std::string description;
};
std::vector<ParameterInfo> parameter_table();
std::string parameter_table_markdown();

// Factories: the cores configured as the scenario says.
plant::Coefficients true_coefficients(const Scenario& scenario);     // with aero_scale
plant::Coefficients nominal_coefficients(const Scenario& scenario);  // without
plant::LongitudinalPlant make_plant(const Scenario& scenario);
plant::State initial_state(const Scenario& scenario);
actuator::Chain make_actuator(const Scenario& scenario);
std::unique_ptr<controller::Controller> make_controller(const Scenario& scenario);

}  // namespace hil::common
