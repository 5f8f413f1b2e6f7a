// hil-rig-check's reading of the run folder after the run (RunFacts, for the judge): metrics.json,
// hil-run's failure line, the role's columns of timeseries.csv, what the consumers' logs say they
// rejected of its topics, and the actuator's safe-state line.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "check_parts.hpp"
#include "hil/framework/node.hpp"

namespace hil::rig_check {

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// timeseries.csv: the role's columns of every recorded row (the recorder reads reliably).
void read_series(const std::string& path, Role role, RunFacts& run) {
  std::ifstream in(path);
  if (!in) return;
  run.series_found = true;
  std::string header;
  std::getline(in, header);
  std::vector<std::string> columns;
  {
    std::stringstream h(header);
    for (std::string c; std::getline(h, c, ',');) columns.push_back(c);
  }
  struct Check {
    std::string column;
    bool bounded;  // |value| <= pi/2 (rad, or rad/s for q)
    std::size_t index;
  };
  std::vector<Check> checks;
  auto want = [&](const char* name, bool bounded) {
    const auto at = std::find(columns.begin(), columns.end(), name);
    if (at != columns.end()) {
      checks.push_back({name, bounded, static_cast<std::size_t>(at - columns.begin())});
    }
  };
  switch (role) {
    case Role::kPlant:
      want("gamma_rad", true);
      want("theta_rad", true);
      want("alpha_rad", true);
      want("q_radps", true);
      want("d_w_radps", false);
      want("d_n_radps2", false);
      break;
    case Role::kActuator:
      want("delta_rad", true);
      break;
    case Role::kController:
      want("u_rad", true);
      want("gamma_d_rad", true);
      break;
  }
  constexpr double kHalfPi = 3.14159265358979323846 / 2.0;
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::vector<std::string> fields;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    fields.clear();
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    const std::uint64_t expected = run.rows++;
    if (fields.empty() || std::strtoull(fields[0].c_str(), nullptr, 10) != expected) {
      run.rows_in_step_order = false;
    }
    for (const auto& check : checks) {
      if (check.index >= fields.size()) continue;
      const double value = std::strtod(fields[check.index].c_str(), nullptr);
      std::string why;
      if (!std::isfinite(value)) {
        why = check.column + " is " + fields[check.index];
      } else if (check.bounded && std::fabs(value) > kHalfPi) {
        why = check.column + " " + fields[check.index] + " beyond +-90 deg";
      }
      if (std::isfinite(value) && check.bounded) {
        double& max = run.max_abs_deg[check.column];
        max = std::max(max, std::fabs(value) * kDeg);
      }
      if (!why.empty() && run.row_violations++ == 0) {
        run.first_row_violation =
            "step " + (fields.empty() ? std::string("?") : fields[0]) + ": " + why;
      }
    }
  }
}

std::vector<std::string> role_topics(Role role) {
  namespace topics = common::topics;
  switch (role) {
    case Role::kPlant:
      return {topics::kPlantState};
    case Role::kActuator:
      return {topics::kActuatorOutput};
    case Role::kController:
      return {topics::kActuatorCommand, topics::kReference, topics::kDiagnostics};
  }
  return {};
}
}  // namespace

RunFacts read_run(const std::string& run_dir, const std::string& console, Role role,
                  const launcher::Child& hil_run) {
  RunFacts run;
  run.hil_run_exit = hil_run.running ? -1 : hil_run.exit_status;
  run.hil_run_exit_ns = hil_run.running ? 0 : hil_run.exit_ns;
  try {
    const std::string text = read_file(run_dir + "/metrics.json");
    if (!text.empty()) {
      run.metrics = nlohmann::json::parse(text);
      run.metrics_found = true;
    }
  } catch (const std::exception& e) {
    spdlog::warn("{}/metrics.json: {}", run_dir, e.what());
  }
  {
    std::ifstream in(console);
    for (std::string line; std::getline(in, line);) {
      const auto at = line.find("the run failed: ");
      if (at != std::string::npos && run.hil_run_error.empty()) {
        run.hil_run_error = line.substr(at + std::strlen("the run failed: "));
      }
    }
  }
  read_series(run_dir + "/timeseries.csv", role, run);
  for (const auto& consumer : consumers_of(role)) {
    std::ifstream in(run_dir + "/" + consumer + ".log");
    std::uint64_t count = 0;
    for (std::string line; std::getline(in, line);) {
      for (const auto& topic : role_topics(role)) {
        if (line.find("rejected " + topic + " sample") != std::string::npos) {
          if (count++ == 0) run.first_rejected_line[consumer] = line;
          break;
        }
      }
    }
    run.rejected_lines[consumer] = count;
  }
  std::ifstream actuator(run_dir + "/actuator.log");
  for (std::string line; std::getline(actuator, line);) {
    const auto at = line.find("safe state: delta");
    if (at != std::string::npos) run.actuator_safe_line = line.substr(at);
  }
  return run;
}

}  // namespace hil::rig_check
