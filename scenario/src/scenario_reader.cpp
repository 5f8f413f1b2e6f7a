// The scenario reader: walks a parsed TOML table, checks every key against the parameter table
// (scenario_params.hpp) and fills a Scenario; then computes what the file leaves to the model (the
// stabiliser trim, the controllers' nominal-model values, cfdsc's actuator knowledge) and checks
// the keys that depend on each other. Files, bases and --set are scenario_load.cpp's.
#include "scenario_reader.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "hil/controller/nussbaum.hpp"
#include "scenario_params.hpp"

namespace hil::common {
namespace scenario_detail {
namespace {

// The zeta in (1, 2) with N(zeta) = target: N falls from 0 at zeta = 1 to -e^4 at 2. cfdsc starts
// its Nussbaum gain at the nominal control gain, N(zeta0) = -1/f3_nominal, not at N(1) = 0 (where
// holding zeta while limited would leave it with no gain). Outside (N(2), 0): the fallback.
double nussbaum_argument_for(double target, double fallback) {
  if (!(target < 0.0) || !(target > controller::nussbaum(2.0))) return fallback;
  double lo = 1.0;
  double hi = 2.0;
  for (int i = 0; i < 100 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (controller::nussbaum(mid) > target) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// Walks a parsed file, checking every key against the table.
class Reader {
 public:
  Reader(std::string file, Scenario& scenario) : file_(std::move(file)), s_(scenario) {}

  void read(const toml::table& root) {
    // Every proper prefix of a parameter key is a table ([controller], [controller.dsc], ...).
    std::set<std::string> tables = {"disturbance"};
    auto add_prefixes = [&](const std::string& key) {
      for (auto dot = key.find('.'); dot != std::string::npos; dot = key.find('.', dot + 1)) {
        tables.insert(key.substr(0, dot));
      }
    };
    for (const auto& p : real_params()) add_prefixes(p.key);
    for (const auto& p : int_params()) add_prefixes(p.key);
    for (const auto& p : bool_params()) add_prefixes(p.key);
    walk(root, "", tables);
    set_stabiliser(root);
    apply_defaults_from_model();
    check_consistency(root);
  }

 private:
  [[noreturn]] void fail(const toml::node* node, const std::string& key,
                         const std::string& message) const {
    const int line = node != nullptr ? static_cast<int>(node->source().begin.line) : 0;
    // A key may come from a base file or a --set override: name where it was written.
    const std::string file = node != nullptr && node->source().path ? *node->source().path : file_;
    throw ScenarioError(file, line, key, message);
  }

  void walk(const toml::table& table, const std::string& prefix,
            const std::set<std::string>& tables) {
    for (const auto& [raw_key, node] : table) {
      const std::string key =
          prefix.empty() ? std::string(raw_key.str()) : prefix + "." + std::string(raw_key.str());
      if (tables.count(key) != 0u) {
        const auto* sub = node.as_table();
        if (sub == nullptr) {
          fail(&node, key, "must be a table ([" + key + "])");
        }
        walk(*sub, key, tables);
        continue;
      }
      read_key(key, node);
    }
  }

  static double number_of(const toml::node& node, bool& ok) {
    ok = true;
    if (const auto* f = node.as_floating_point()) return f->get();
    if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
    ok = false;
    return 0;
  }

  std::string string_of(const toml::node& node, const std::string& key) const {
    const auto* str = node.as_string();
    if (str == nullptr) fail(&node, key, "wrong type: expected a string");
    return str->get();
  }

  std::string member_of(const toml::node& node, const std::string& key,
                        const std::vector<std::string>& allowed) const {
    std::string value = string_of(node, key);
    if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
      fail(&node, key, "'" + value + "' is not one of: " + join(allowed));
    }
    return value;
  }

  void read_key(const std::string& key, const toml::node& node) {
    seen_.insert(key);
    for (const auto& p : real_params()) {
      if (p.key == key) {
        bool ok = false;
        const double value = number_of(node, ok);
        if (!ok) fail(&node, key, "wrong type: expected a number in " + p.unit);
        if (!std::isfinite(value) || value < p.min || value > p.max) {
          fail(&node, key,
               "value " + format_real(value) + " out of range " + format_range(p.min, p.max) + " " +
                   p.unit);
        }
        p.ref(s_) = value * p.scale;
        return;
      }
    }
    for (const auto& p : int_params()) {
      if (p.key == key) {
        const auto* i = node.as_integer();
        if (i == nullptr) fail(&node, key, "wrong type: expected an integer");
        if (i->get() < p.min || i->get() > p.max) {
          fail(&node, key,
               "value " + std::to_string(i->get()) + " out of range [" + std::to_string(p.min) +
                   ", " + std::to_string(p.max) + "]");
        }
        p.ref(s_) = static_cast<int>(i->get());
        return;
      }
    }
    for (const auto& p : bool_params()) {
      if (p.key == key) {
        const auto* b = node.as_boolean();
        if (b == nullptr) fail(&node, key, "wrong type: expected true or false");
        p.ref(s_) = b->get();
        return;
      }
    }
    if (key == "base") {
      return;  // resolved by the loader before this walk
    } else if (key == "name") {
      s_.name = string_of(node, key);
      if (s_.name.empty() || s_.name.size() > 63) fail(&node, key, "must have 1 to 63 characters");
    } else if (key == "description") {
      s_.description = string_of(node, key);
    } else if (key == "aircraft.preset") {
      member_of(node, key, {"stevens-medium-transport"});
    } else if (key == "aircraft.elevator_sign") {
      s_.aircraft.elevator_sign = member_of(node, key, kElevatorSigns) == kElevatorSigns[0]
                                      ? plant::ElevatorSign::kNoseUpPositive
                                      : plant::ElevatorSign::kTrailingEdgeDownPositive;
    } else if (key == "controller.law") {
      s_.law = member_of(node, key, kLaws);
    } else if (key == "controller.cfdsc.inverse") {
      const std::string inverse = member_of(node, key, kInverses);
      s_.cfdsc.inverse = inverse == "dead_zone"  ? controller::ActuatorInverse::kDeadZone
                         : inverse == "backlash" ? controller::ActuatorInverse::kBacklash
                                                 : controller::ActuatorInverse::kNone;
    } else if (key == "actuator.chain") {
      const auto* array = node.as_array();
      if (array == nullptr) fail(&node, key, "wrong type: expected a list of stage names");
      s_.actuator_chain.clear();
      for (const auto& element : *array) {
        s_.actuator_chain.push_back(member_of(element, key, kStageNames));
      }
    } else if (key == "disturbance.d_w" || key == "disturbance.d_n") {
      read_disturbance(key, node, key == "disturbance.d_w" ? s_.d_w : s_.d_n);
    } else {
      fail(&node, key, "unknown key" + suggestion(key));
    }
  }

  static std::string suggestion(const std::string& key) {
    // The known key sharing the longest prefix with the unknown one: usually the intended one.
    std::string best;
    std::size_t best_len = 0;
    auto consider = [&](const std::string& known) {
      std::size_t n = 0;
      while (n < known.size() && n < key.size() && known[n] == key[n]) ++n;
      if (n > best_len) {
        best_len = n;
        best = known;
      }
    };
    for (const auto& p : real_params()) consider(p.key);
    for (const auto& p : int_params()) consider(p.key);
    for (const auto& p : bool_params()) consider(p.key);
    for (const char* k :
         {"name", "description", "aircraft.preset", "aircraft.elevator_sign", "controller.law",
          "controller.cfdsc.inverse", "actuator.chain", "disturbance.d_w", "disturbance.d_n"}) {
      consider(k);
    }
    return best_len >= 3 ? " (did you mean '" + best + "'?)" : "";
  }

  void read_disturbance(const std::string& key, const toml::node& node,
                        std::vector<plant::DisturbanceComponent>& out) {
    const auto* array = node.as_array();
    if (array == nullptr || (!array->empty() && !array->is_array_of_tables())) {
      fail(&node, key, "expected a list of tables ([[" + key + "]])");
    }
    out.clear();
    std::size_t index = 0;
    for (const auto& element : *array) {
      const auto& table = *element.as_table();
      const std::string item = key + "[" + std::to_string(index++) + "]";
      plant::DisturbanceComponent c;
      bool has_kind = false;
      for (const auto& [raw, value] : table) {
        const std::string sub(raw.str());
        const std::string full = item + "." + sub;
        if (sub == "kind") {
          const std::string kind = member_of(value, full, kDisturbanceKinds);
          c.kind = value_of(kind, kDisturbanceKindNames,
                            plant::DisturbanceComponent::Kind::kBandLimitedNoise);
          has_kind = true;
        } else if (sub == "seed" || sub == "noise_components") {
          const auto* i = value.as_integer();
          if (i == nullptr) fail(&value, full, "wrong type: expected an integer");
          const std::int64_t lo = sub == "seed" ? 0 : 1;
          const std::int64_t hi = sub == "seed" ? std::numeric_limits<std::int64_t>::max() : 4096;
          if (i->get() < lo || i->get() > hi) {
            fail(&value, full,
                 "value " + std::to_string(i->get()) + " out of range [" + std::to_string(lo) +
                     ", " + std::to_string(hi) + "]");
          }
          if (sub == "seed") {
            c.seed = static_cast<std::uint64_t>(i->get());
          } else {
            c.noise_components = static_cast<int>(i->get());
          }
        } else {
          const auto it = std::find_if(kDisturbanceReals.begin(), kDisturbanceReals.end(),
                                       [&](const DisturbanceKey& k) { return sub == k.key; });
          if (it == kDisturbanceReals.end()) {
            fail(&value, full,
                 "unknown key (known: kind, amplitude, frequency_radps, phase_rad, start_time_s, "
                 "bandwidth_hz, seed, noise_components)");
          }
          bool ok = false;
          const double v = number_of(value, ok);
          if (!ok) fail(&value, full, "wrong type: expected a number");
          if (!std::isfinite(v) || v < it->min || v > it->max) {
            fail(&value, full,
                 "value " + format_real(v) + " out of range " + format_range(it->min, it->max));
          }
          double* target = sub == "amplitude"         ? &c.amplitude
                           : sub == "frequency_radps" ? &c.frequency_radps
                           : sub == "phase_rad"       ? &c.phase_rad
                           : sub == "start_time_s"    ? &c.start_time_s
                                                      : &c.bandwidth_hz;
          *target = v;
        }
      }
      if (!has_kind) fail(&element, item + ".kind", "missing: one of " + join(kDisturbanceKinds));
      out.push_back(c);
    }
  }

  // The stabiliser incidence: the trim one if asked for (it replaces a value in the file only if
  // they agree, so a canonical file reads back), then checked against the travel.
  void set_stabiliser(const toml::table& root) {
    auto node_at = [&](const std::string& key) -> const toml::node* {
      return root.at_path(key).node();
    };
    const std::string incidence_key = "aircraft.stabiliser.incidence_deg";
    double& incidence = s_.aircraft.stabiliser_incidence_rad;
    if (s_.stabiliser.trim) {
      double trimmed = 0.0;
      try {
        trimmed =
            plant::stabiliser_trim_incidence(s_.aircraft, s_.aero_scale, s_.initial.gamma_rad);
      } catch (const std::invalid_argument& e) {
        fail(node_at("aircraft.stabiliser.trim"), "aircraft.stabiliser.trim", e.what());
      }
      if (seen_.count(incidence_key) != 0u && std::fabs(incidence - trimmed) > 1e-9) {
        fail(node_at(incidence_key), incidence_key,
             "set to " + format_real(incidence / kDeg) + " deg, but aircraft.stabiliser.trim = " +
                 "true computes " + format_real(trimmed / kDeg) + " deg; set one of the two");
      }
      incidence = trimmed;
    }
    if (s_.stabiliser.min_rad >= s_.stabiliser.max_rad) {
      fail(node_at("aircraft.stabiliser.min_deg"), "aircraft.stabiliser.min_deg",
           "must be less than max_deg");
    }
    if (incidence < s_.stabiliser.min_rad || incidence > s_.stabiliser.max_rad) {
      const std::string key = s_.stabiliser.trim ? "aircraft.stabiliser.trim" : incidence_key;
      fail(node_at(key), key,
           "stabiliser incidence " + format_real(incidence / kDeg) +
               " deg is outside its travel [" + format_real(s_.stabiliser.min_rad / kDeg) + ", " +
               format_real(s_.stabiliser.max_rad / kDeg) + "] deg");
    }
  }

  void apply_defaults_from_model() {
    const plant::Coefficients nominal = nominal_coefficients(s_);
    if (seen_.count("controller.dsc.f5_nominal_per_s") == 0u) s_.dsc.f5_nominal_per_s = nominal.f5;
    if (seen_.count("controller.dsc.f3_nominal_per_s2") == 0u)
      s_.dsc.f3_nominal_per_s2 = nominal.f3;
    if (seen_.count("controller.pid.f5_nominal_per_s") == 0u) s_.pid.f5_nominal_per_s = nominal.f5;
    // The PID's elevator feed-forward defaults to the untrimmed aircraft's 18.5 deg; with a
    // stabiliser set, the nominal trim elevator is what the feed-forward means.
    if (s_.aircraft.stabiliser_incidence_rad != 0.0 &&
        seen_.count("controller.pid.elevator_trim_deg") == 0u) {
      s_.pid.elevator_trim_rad = plant::trim(nominal, s_.initial.gamma_rad).delta_rad;
    }
    apply_cfdsc_defaults(nominal);
  }

  // cfdsc knows the nominal model and its actuator: what the file does not set comes from the
  // nominal aircraft and from the scenario's actuator chain (the law is told the servo it drives).
  void apply_cfdsc_defaults(const plant::Coefficients& nominal) {
    controller::CfdscParams& c = s_.cfdsc;
    auto unset = [&](const char* leaf) {
      return seen_.count(std::string("controller.cfdsc.") + leaf) == 0u;
    };
    auto in_chain = [&](const char* stage) {
      return std::find(s_.actuator_chain.begin(), s_.actuator_chain.end(), stage) !=
             s_.actuator_chain.end();
    };
    if (unset("f5_nominal_per_s")) c.dsc.f5_nominal_per_s = nominal.f5;
    if (unset("f3_nominal_per_s2")) c.dsc.f3_nominal_per_s2 = nominal.f3;
    if (unset("zeta0") && c.dsc.f3_nominal_per_s2 != 0.0) {
      c.dsc.zeta0 = nussbaum_argument_for(-1.0 / c.dsc.f3_nominal_per_s2, c.dsc.zeta0);
    }
    if (unset("f0_nominal_radps2")) c.f0_nominal_radps2 = nominal.f0;
    if (unset("f1_nominal_per_s")) c.f1_nominal_per_s = nominal.f1;
    if (unset("f2_nominal_per_s2")) c.f2_nominal_per_s2 = nominal.f2;
    if (unset("f4_nominal_per_s")) c.f4_nominal_per_s = nominal.f4;
    if (unset("f6_nominal_radps")) c.f6_nominal_radps = nominal.f6;
    if (unset("delta_trim_deg")) {
      c.delta_trim_rad = plant::trim(nominal, s_.initial.gamma_rad).delta_rad;
    }
    if (unset("delta_min_deg")) {
      c.delta_min_rad = in_chain("saturation") ? s_.saturation.min_rad : -90.0 * kDeg;
    }
    if (unset("delta_max_deg")) {
      c.delta_max_rad = in_chain("saturation") ? s_.saturation.max_rad : 90.0 * kDeg;
    }
    if (unset("delta_rate_max_degps")) {
      c.delta_rate_max_radps = in_chain("rate_limit") ? s_.rate_limit.max_rate_radps : 1e4 * kDeg;
    }
    if (unset("lag_time_constant_s")) {
      c.lag_time_constant_s = in_chain("lag") ? s_.lag.time_constant_s : 0.0;
    }
    if (unset("inverse")) {
      // The first of the two nonlinearities in the chain (a chain normally has one).
      c.inverse = controller::ActuatorInverse::kNone;
      for (const auto& stage : s_.actuator_chain) {
        if (stage == "dead_zone") {
          c.inverse = controller::ActuatorInverse::kDeadZone;
          break;
        }
        if (stage == "backlash") {
          c.inverse = controller::ActuatorInverse::kBacklash;
          break;
        }
      }
    }
    if (unset("dead_zone_slope_right")) c.dead_zone_slope_right = s_.dead_zone.slope_right;
    if (unset("dead_zone_slope_left")) c.dead_zone_slope_left = s_.dead_zone.slope_left;
    if (unset("dead_zone_break_right_rad")) {
      c.dead_zone_break_right_rad = s_.dead_zone.break_right_rad;
    }
    if (unset("dead_zone_break_left_rad")) {
      c.dead_zone_break_left_rad = s_.dead_zone.break_left_rad;
    }
    if (unset("backlash_slope")) c.backlash_slope = s_.backlash.slope;
    if (unset("backlash_right_rad")) c.backlash_right_rad = s_.backlash.right_rad;
    if (unset("backlash_left_rad")) c.backlash_left_rad = s_.backlash.left_rad;
    if (unset("backlash_initial_output_rad")) {
      c.backlash_initial_output_rad = s_.backlash.initial_output_rad;
    }
  }

  void check_consistency(const toml::table& root) const {
    auto node_at = [&](const std::string& key) -> const toml::node* {
      return root.at_path(key).node();
    };
    const RunSettings& r = s_.run;
    if (r.eval_end_s > r.duration_s + 1e-12) {
      fail(node_at("run.eval_end_s"), "run.eval_end_s",
           "evaluation window ends at " + format_real(r.eval_end_s) +
               " s, after the run's duration " + format_real(r.duration_s) + " s");
    }
    if (r.eval_start_s >= r.eval_end_s) {
      fail(node_at("run.eval_start_s"), "run.eval_start_s", "must be less than run.eval_end_s");
    }
    const double steps = r.duration_s / r.dt_s;
    if (std::fabs(steps - std::round(steps)) > 1e-6 * steps) {
      fail(node_at("run.duration_s"), "run.duration_s",
           "must be a whole number of steps of run.dt_s");
    }
    const double dt_ns = r.dt_s * 1e9;
    if (std::fabs(dt_ns - std::round(dt_ns)) > 1e-6) {
      fail(node_at("run.dt_s"), "run.dt_s", "must be a whole number of nanoseconds");
    }
    if (s_.dsc.rbf.centre_min >= s_.dsc.rbf.centre_max) {
      fail(node_at("controller.dsc.rbf_centre_min"), "controller.dsc.rbf_centre_min",
           "must be less than controller.dsc.rbf_centre_max");
    }
    if (s_.cargo_enabled && !(s_.cargo.cargo_mass_kg < s_.aircraft.mass_kg)) {
      fail(node_at("cargo.mass_kg"), "cargo.mass_kg",
           "the cargo (" + format_real(s_.cargo.cargo_mass_kg) +
               " kg) must be lighter than the aircraft that carries it (aircraft.mass_kg = " +
               format_real(s_.aircraft.mass_kg) + " kg)");
    }
    if (s_.saturation.min_rad >= s_.saturation.max_rad) {
      fail(node_at("actuator.saturation.min_deg"), "actuator.saturation.min_deg",
           "must be less than max_deg");
    }
    if (s_.cfdsc.dsc.rbf.centre_min >= s_.cfdsc.dsc.rbf.centre_max) {
      fail(node_at("controller.cfdsc.rbf_centre_min"), "controller.cfdsc.rbf_centre_min",
           "must be less than controller.cfdsc.rbf_centre_max");
    }
    if (s_.cfdsc.delta_min_rad >= s_.cfdsc.delta_max_rad) {
      fail(node_at("controller.cfdsc.delta_min_deg"), "controller.cfdsc.delta_min_deg",
           "must be less than controller.cfdsc.delta_max_deg");
    }
    if (s_.cfdsc.delta_trim_rad < s_.cfdsc.delta_min_rad ||
        s_.cfdsc.delta_trim_rad > s_.cfdsc.delta_max_rad) {
      fail(node_at("controller.cfdsc.delta_trim_deg"), "controller.cfdsc.delta_trim_deg",
           "trim feed-forward " + format_real(s_.cfdsc.delta_trim_rad / kDeg) +
               " deg is outside controller.cfdsc.delta_min_deg..delta_max_deg");
    }
    std::set<std::string> stages;
    for (const auto& stage : s_.actuator_chain) {
      if (!stages.insert(stage).second) {
        fail(node_at("actuator.chain"), "actuator.chain", "stage '" + stage + "' appears twice");
      }
    }
  }

  std::string file_;
  Scenario& s_;
  std::set<std::string> seen_;
};

}  // namespace

Scenario scenario_from_table(const toml::table& root, const std::string& source_name) {
  Scenario scenario;
  scenario.source_file = source_name;
  Reader(source_name, scenario).read(root);
  return scenario;
}

}  // namespace scenario_detail

ScenarioError::ScenarioError(std::string file, int line, std::string key,
                             const std::string& message)
    : std::runtime_error(file + ":" + (line > 0 ? std::to_string(line) + ":" : std::string()) +
                         (key.empty() ? std::string(" ") : " key '" + key + "': ") + message),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

}  // namespace hil::common
