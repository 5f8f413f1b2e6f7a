// hil-plant-replay: the scenario's plant, without a controller, for bench/bound.py (docs/bound.md).
//
//   hil-plant-replay SCENARIO [--set K=V ...] --export FILE.json
//       everything the clairvoyant bound needs, computed by the project's own code so that the
//       Python side re-implements nothing: the true coefficients f0..f6 of eq (1) (stabiliser
//       included), x(0), the step, the metrics window as sample indices, gamma_d and gamma_d_dot
//       at every t_k, d_w and d_n at t_k and at t_k + dt/2 (the RK4 mid points), and the actuator
//       chain with its parameters, and the canonical scenario text.
//   hil-plant-replay SCENARIO [--set K=V ...] --replay DELTA.csv [--json]
//       integrates the scenario's nonlinear plant (make_plant: the same RK4 code and sub-steps as
//       hil-sim) with delta(t) from the CSV (columns t_s, delta_rad; zero-order hold) and prints
//       the tracking RMS / max over the window with hil-sim's own MetricsAccumulator, so the
//       numbers are computed exactly as docs/metrics.md defines them.
//
// Exit status: 0 ok, 1 the replayed plant diverged, 2 bad command line, scenario or CSV.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hil/common/step.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitDiverged = 1;
constexpr int kExitUsage = 2;

// A problem with an input file, reported as "FILE:LINE: column 'C': MESSAGE".
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The metrics window in sample indices, with the same test as MetricsAccumulator::add (t_k within
// [start, end] up to 1e-12 s); first > last if no step falls inside.
void window_steps(const hil::common::Scenario& s, std::int64_t& first, std::int64_t& last) {
  first = -1;
  last = -2;
  const std::int64_t dt_ns = s.dt_ns();
  const std::uint64_t steps = s.steps();
  for (std::uint64_t k = 0; k < steps; ++k) {
    const double t = hil::common::step_time_s(k, dt_ns);
    if (t >= s.run.eval_start_s - 1e-12 && t <= s.run.eval_end_s + 1e-12) {
      if (first < 0) first = static_cast<std::int64_t>(k);
      last = static_cast<std::int64_t>(k);
    }
  }
}

nlohmann::json chain_json(const hil::common::Scenario& s) {
  nlohmann::json chain = nlohmann::json::array();
  for (const std::string& stage : s.actuator_chain) {
    nlohmann::json j;
    j["stage"] = stage;
    if (stage == "dead_zone") {
      j["slope_right"] = s.dead_zone.slope_right;
      j["slope_left"] = s.dead_zone.slope_left;
      j["break_right_rad"] = s.dead_zone.break_right_rad;
      j["break_left_rad"] = s.dead_zone.break_left_rad;
    } else if (stage == "backlash") {
      j["slope"] = s.backlash.slope;
      j["right_rad"] = s.backlash.right_rad;
      j["left_rad"] = s.backlash.left_rad;
      j["initial_output_rad"] = s.backlash.initial_output_rad;
    } else if (stage == "general_form") {
      j["slope_mean"] = s.general_form.slope_mean;
      j["slope_amplitude"] = s.general_form.slope_amplitude;
      j["slope_frequency_radps"] = s.general_form.slope_frequency_radps;
      j["offset_amplitude_rad"] = s.general_form.offset_amplitude_rad;
      j["offset_width_rad"] = s.general_form.offset_width_rad;
    } else if (stage == "saturation") {
      j["min_rad"] = s.saturation.min_rad;
      j["max_rad"] = s.saturation.max_rad;
    } else if (stage == "rate_limit") {
      j["max_rate_radps"] = s.rate_limit.max_rate_radps;
      j["initial_output_rad"] = s.rate_limit.initial_output_rad;
    } else if (stage == "lag") {
      j["time_constant_s"] = s.lag.time_constant_s;
      j["initial_output_rad"] = s.lag.initial_output_rad;
    }
    chain.push_back(j);
  }
  return chain;
}

// The stage's parameters if the chain has it, else null (the bound's "limits" block).
nlohmann::json stage_or_null(const nlohmann::json& chain, const std::string& name) {
  for (const auto& stage : chain) {
    if (stage["stage"] == name) return stage;
  }
  return nullptr;
}

nlohmann::json export_json(const hil::common::Scenario& s) {
  using namespace hil;
  const plant::Coefficients c = common::true_coefficients(s);
  const plant::State x0 = common::initial_state(s);
  const plant::Disturbance d_w(s.d_w);
  const plant::Disturbance d_n(s.d_n);
  const std::int64_t dt_ns = s.dt_ns();
  const double dt_s = static_cast<double>(dt_ns) * 1e-9;
  const std::uint64_t steps = s.steps();
  std::int64_t first = 0, last = 0;
  window_steps(s, first, last);

  nlohmann::json j;
  j["scenario"] = s.name;
  j["law"] = s.law;
  j["digest"] = common::scenario_digest(s);
  // The canonical scenario as run (every key explicit): bound.py reads from it the options of the
  // plant that this export does not carry (e.g. [cargo], which eq (1) linearised cannot represent)
  // and refuses them, instead of bounding a different plant.
  j["canonical_toml"] = common::to_toml(s);
  j["coefficients"] = {{"f0", c.f0}, {"f1", c.f1}, {"f2", c.f2}, {"f3", c.f3},
                       {"f4", c.f4}, {"f5", c.f5}, {"f6", c.f6}};
  j["stabiliser_incidence_rad"] = s.aircraft.stabiliser_incidence_rad;
  j["x0"] = {x0.gamma_rad, x0.theta_rad, x0.q_radps};
  j["dt_s"] = dt_s;
  j["dt_ns"] = dt_ns;
  j["steps"] = steps;
  j["rk4_substeps"] = s.run.rk4_substeps;
  j["command_delay_steps"] = s.run.command_delay_steps;
  j["output_delay_steps"] = s.run.output_delay_steps;
  j["eval_window_s"] = {s.run.eval_start_s, s.run.eval_end_s};
  // Window samples: k = first..last inclusive, e_k = gamma(t_k) - gamma_d(t_k) (docs/metrics.md).
  j["window_first_step"] = first;
  j["window_last_step"] = last;
  const nlohmann::json chain = chain_json(s);
  j["chain"] = chain;
  j["limits"] = {{"saturation", stage_or_null(chain, "saturation")},
                 {"rate_limit", stage_or_null(chain, "rate_limit")},
                 {"lag", stage_or_null(chain, "lag")}};

  // Per step k = 0..steps-1: t_k, the reference, and the disturbances at t_k and t_k + dt/2; the
  // end point t_steps as well, so [t_k, t_{k+1}] has its three Simpson/RK4 points.
  std::vector<double> t(steps + 1), gd(steps + 1), gd_dot(steps + 1), dw(steps + 1), dw_mid(steps),
      dn(steps + 1), dn_mid(steps);
  for (std::uint64_t k = 0; k <= steps; ++k) {
    t[k] = common::step_time_s(k, dt_ns);
    const controller::ReferenceSample r = controller::reference_at(s.reference, t[k]);
    gd[k] = r.gamma_d_rad;
    gd_dot[k] = r.gamma_d_dot_radps;
    dw[k] = d_w.value(t[k]);
    dn[k] = d_n.value(t[k]);
    if (k < steps) {
      dw_mid[k] = d_w.value(t[k] + 0.5 * dt_s);
      dn_mid[k] = d_n.value(t[k] + 0.5 * dt_s);
    }
  }
  j["t_s"] = t;
  j["gamma_d_rad"] = gd;
  j["gamma_d_dot_radps"] = gd_dot;
  j["d_w_radps"] = dw;
  j["d_w_mid_radps"] = dw_mid;
  j["d_n_radps2"] = dn;
  j["d_n_mid_radps2"] = dn_mid;
  return j;
}

// delta(t) as rows (t_s, delta_rad), strictly increasing in t, finite.
struct DeltaSeries {
  std::vector<double> t, delta;
};

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\r')) cell.pop_back();
    std::size_t start = 0;
    while (start < cell.size() && cell[start] == ' ') ++start;
    cells.push_back(cell.substr(start));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

DeltaSeries read_delta_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line))
    throw InputError(path + ":1: empty file (want a header t_s,delta_rad)");
  const std::vector<std::string> header = split_csv(line);
  int col_t = -1, col_d = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "t_s") col_t = static_cast<int>(i);
    if (header[i] == "delta_rad") col_d = static_cast<int>(i);
  }
  if (col_t < 0) throw InputError(path + ":1: column 't_s': missing from the header");
  if (col_d < 0) throw InputError(path + ":1: column 'delta_rad': missing from the header");
  DeltaSeries series;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv(line);
    auto number = [&](int col, const char* name) {
      const std::string where = path + ":" + std::to_string(line_no) + ": column '" + name + "': ";
      if (col >= static_cast<int>(cells.size())) throw InputError(where + "missing");
      const std::string& text = cells[static_cast<std::size_t>(col)];
      std::size_t used = 0;
      double value = 0;
      try {
        value = std::stod(text, &used);
      } catch (const std::exception&) {
        throw InputError(where + "not a number: '" + text + "'");
      }
      if (used != text.size()) throw InputError(where + "not a number: '" + text + "'");
      if (!std::isfinite(value)) throw InputError(where + "not finite: '" + text + "'");
      return value;
    };
    const double t = number(col_t, "t_s");
    const double d = number(col_d, "delta_rad");
    if (!series.t.empty() && !(t > series.t.back())) {
      throw InputError(path + ":" + std::to_string(line_no) + ": column 't_s': not increasing (" +
                       cells[static_cast<std::size_t>(col_t)] + " after " +
                       std::to_string(series.t.back()) + ")");
    }
    series.t.push_back(t);
    series.delta.push_back(d);
  }
  if (series.t.empty()) throw InputError(path + ":2: no data rows");
  return series;
}

struct ReplayResult {
  nlohmann::json metrics;
  bool diverged = false;
  std::string end_reason;
};

// The plant stepped as in sim/src/in_process_runner.cpp, with delta_k = delta(t_k) from the
// series (zero-order hold: the last row at or before t_k; 1e-9 s slack so a time printed in
// decimal still picks its own row). The record fields the metrics read are filled as the runner
// fills them; u is the replayed delta (there is no controller).
ReplayResult replay(const hil::common::Scenario& s, const DeltaSeries& series,
                    const std::string& path) {
  using namespace hil;
  plant::LongitudinalPlant plant = common::make_plant(s);
  const plant::Disturbance d_w(s.d_w);
  const plant::Disturbance d_n(s.d_n);
  const std::int64_t dt_ns = s.dt_ns();
  const double dt_s = static_cast<double>(dt_ns) * 1e-9;
  const std::uint64_t steps = s.steps();
  if (series.t.front() > 1e-9) {
    throw InputError(path + ":2: column 't_s': the first row (" + std::to_string(series.t.front()) +
                     " s) must be at or before t = 0: the series must cover the run");
  }
  common::MetricsAccumulator metrics(s);
  ReplayResult result;
  result.end_reason = "completed";
  std::size_t row = 0;
  common::StepRecord record;
  for (std::uint64_t k = 0; k < steps; ++k) {
    const double t_s = common::step_time_s(k, dt_ns);
    while (row + 1 < series.t.size() && series.t[row + 1] <= t_s + 1e-9) ++row;
    const double delta = series.delta[row];
    const plant::State x = plant.state();
    if (plant::state_runaway(x)) {
      result.diverged = true;
      result.end_reason =
          "diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k);
      break;
    }
    record.step = k;
    record.t_s = t_s;
    record.gamma_d_rad = controller::reference_at(s.reference, t_s).gamma_d_rad;
    record.gamma_rad = x.gamma_rad;
    record.theta_rad = x.theta_rad;
    record.q_radps = x.q_radps;
    record.alpha_rad = x.theta_rad - x.gamma_rad;
    record.u_rad = delta;
    record.delta_rad = delta;
    record.d_w_radps = d_w.value(t_s);
    record.d_n_radps2 = d_n.value(t_s);
    metrics.add(record);
    plant.step(t_s, dt_s, delta);
  }
  result.metrics = metrics.finish(0.0, !result.diverged, result.end_reason, 0);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-plant-replay: the scenario's plant for bench/bound.py (docs/bound.md)"};
  std::string scenario_path, export_path, replay_path;
  std::vector<std::string> overrides;
  bool as_json = false;
  app.add_option("scenario", scenario_path, "scenario file (TOML)")->required();
  app.add_option("--set", overrides, "override a scenario key: KEY=VALUE (repeatable)");
  auto* export_opt =
      app.add_option("--export", export_path, "write the bound's inputs as JSON to FILE");
  auto* replay_opt =
      app.add_option("--replay", replay_path,
                     "integrate the nonlinear plant with delta(t) from a CSV (t_s,delta_rad)");
  export_opt->excludes(replay_opt);
  app.add_flag("--json", as_json, "--replay: print the metrics as JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);
    return status == 0 ? kExitOk : kExitUsage;
  }
  if (export_path.empty() && replay_path.empty()) {
    std::cerr << "hil-plant-replay: give --export FILE or --replay FILE (see --help)\n";
    return kExitUsage;
  }

  hil::common::Scenario scenario;
  try {
    scenario = hil::common::load_scenario(scenario_path, overrides);
  } catch (const hil::common::ScenarioError& e) {
    std::cerr << "hil-plant-replay: " << e.what() << "\n";
    return kExitUsage;
  }

  try {
    if (!export_path.empty()) {
      const std::string text = export_json(scenario).dump();
      hil::common::write_file_atomic(export_path, text + "\n");
      return kExitOk;
    }
    const DeltaSeries series = read_delta_csv(replay_path);
    const ReplayResult r = replay(scenario, series, replay_path);
    const nlohmann::json& m = r.metrics;
    nlohmann::json out;
    for (const char* key :
         {"scenario", "end_reason", "complete", "steps", "eval_window_s", "eval_steps",
          "tracking_rms_deg", "tracking_max_deg", "delta_max_abs_deg", "delta_rate_max_degps"}) {
      out[key] = m[key];
    }
    if (as_json) {
      std::cout << out.dump(2) << "\n";
    } else {
      auto number = [&](const char* key) -> std::string {
        if (out[key].is_null()) return "n/a";
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%.6g", out[key].get<double>());
        return buffer;
      };
      std::printf("%-22s %s\n", "scenario", scenario.name.c_str());
      std::printf("%-22s %s\n", "end", r.end_reason.c_str());
      for (const char* key :
           {"tracking_rms_deg", "tracking_max_deg", "delta_max_abs_deg", "delta_rate_max_degps"}) {
        std::printf("%-22s %s\n", key, number(key).c_str());
      }
    }
    return r.diverged ? kExitDiverged : kExitOk;
  } catch (const InputError& e) {
    std::cerr << "hil-plant-replay: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "hil-plant-replay: " << e.what() << "\n";
    return kExitUsage;
  }
}
