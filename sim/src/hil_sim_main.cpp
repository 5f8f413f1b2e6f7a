// hil-sim: runs a scenario in one process and writes its run folder (docs/metrics.md).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include "hil/common/process.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"
#include "hil/sim/in_process_runner.hpp"

namespace {

void print_summary(const nlohmann::json& m) {
  auto number = [&](const char* key) -> std::string {
    if (!m.contains(key) || m[key].is_null()) return "n/a";
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.4g", m[key].get<double>());
    return buffer;
  };
  std::printf("%-28s %s\n", "scenario", m["scenario"].get<std::string>().c_str());
  std::printf("%-28s %s\n", "law", m["law"].get<std::string>().c_str());
  std::printf("%-28s %s\n", "end", m["end_reason"].get<std::string>().c_str());
  for (const char* key :
       {"tracking_rms_deg", "tracking_max_deg", "u_max_abs_deg", "delta_max_abs_deg",
        "delta_rate_max_degps", "zeta_max", "dead_band_fraction", "backlash_hold_fraction",
        "saturated_fraction", "sim_time_s", "wall_time_s", "real_time_factor"}) {
    std::printf("%-28s %s\n", key, number(key).c_str());
  }
  std::printf("%-28s %llu\n", "steps",
              static_cast<unsigned long long>(m["steps"].get<std::uint64_t>()));
  std::printf("%-28s %llu\n", "guard_steps",
              static_cast<unsigned long long>(m["guard_steps"].get<std::uint64_t>()));
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hil;
  CLI::App app{"hil-sim: run a scenario in one process (the reference for distributed runs)"};
  common::CommonOptions options;
  std::string scenario_path;
  std::string out_dir;
  bool no_figures = false;
  bool list_params = false;
  bool check_only = false;
  std::vector<std::string> overrides;
  app.add_option("scenario", scenario_path, "scenario file (TOML)");
  app.add_option("--out,-o", out_dir, "run folder to write (default: runs/<name>)");
  app.add_flag("--no-figures", no_figures, "skip the gnuplot figures");
  app.add_flag("--list-params", list_params,
               "print every scenario parameter (markdown table) and exit");
  app.add_option("--set", overrides,
                 "override a scenario key: KEY=VALUE (repeatable), e.g. controller.law=pid");
  app.add_flag("--check", check_only,
               "load and check the scenario, print it canonically, and exit");
  common::add_common_options(app, options, common::kLogOptions);
  if (const int status = common::parse_command_line(app, argc, argv); status >= 0) return status;

  if (list_params) {
    std::cout << common::parameter_table_markdown();
    return common::kExitOk;
  }
  auto log = common::make_logger("sim", options.log_level);
  if (scenario_path.empty()) {
    log->error("no scenario given (see --help)");
    return common::kExitUsage;
  }

  common::Scenario scenario;
  try {
    scenario = common::load_scenario(scenario_path, overrides);
  } catch (const common::ScenarioError& e) {
    log->error("{}", e.what());
    return common::kExitUsage;
  }
  if (check_only) {
    std::cout << common::to_toml(scenario);
    return common::kExitOk;
  }
  if (out_dir.empty()) out_dir = "runs/" + scenario.name;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    log->error("{}: cannot create the run folder: {}", out_dir, ec.message());
    return common::kExitFailure;
  }
  auto file_log = common::make_logger("sim-file", options.log_level, out_dir + "/hil-sim.log");
  common::Shutdown::install();

  common::write_file_atomic(out_dir + "/scenario.toml", common::to_toml(scenario));
  common::MetricsAccumulator metrics(scenario);
  sim::RunOutcome outcome;
  double wall_time_s = 0;
  try {
    common::TimeSeriesWriter series(out_dir + "/timeseries.csv");
    file_log->info("scenario {} ({}), law {}, {} steps of {} ns", scenario.name, scenario_path,
                   scenario.law, scenario.steps(), scenario.dt_ns());
    const auto start = std::chrono::steady_clock::now();
    outcome = sim::run_in_process(
        scenario,
        [&](const common::StepRecord& record) {
          series.write(record);
          metrics.add(record);
        },
        [] { return common::Shutdown::requested(); });
    wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    series.flush();
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return common::kExitFailure;
  }
  const nlohmann::json m = metrics.finish(wall_time_s, outcome.complete, outcome.end_reason);
  common::write_file_atomic(out_dir + "/metrics.json", m.dump(2) + "\n");
  if (outcome.cargo_exit_time_s) {
    file_log->info("cargo left over the ramp at t = {:.3f} s", *outcome.cargo_exit_time_s);
  }
  file_log->info("{} after {} steps, {:.3f} s wall", outcome.end_reason, outcome.steps_completed,
                 wall_time_s);

  if (!no_figures) {
    std::string error;
    if (!common::write_figures(out_dir, scenario.name + " (" + scenario.law + ")", error)) {
      log->warn("{}", error);
    }
  }
  print_summary(m);
  std::printf("%-28s %s\n", "run folder", out_dir.c_str());
  if (outcome.end_reason == "interrupted") return common::kExitInterrupted;
  return outcome.complete ? common::kExitOk : common::kExitFailure;
}
