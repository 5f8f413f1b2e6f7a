// hil-run's run plan: the command line and the scenario in, the run's processes out (each child's
// command line, the clock's required list, the recorder's node options, the deadline). Pure: no
// process is started and no file is touched, except by remove_previous_outputs, which says so.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "hil/common/names.hpp"
#include "hil/common/realtime_options.hpp"
#include "hil/framework/node_options.hpp"
#include "hil/launcher/supervisor.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::launcher {

// hil-run's command line (docs/running-distributed.md).
struct RunOptions {
  std::string scenario_path;
  std::string out_dir;
  std::vector<std::string> external;
  std::vector<std::string> expect;  // extra participants in the barrier, started by the user
  std::vector<std::string> overrides;
  double rtf = 0.0;
  bool rtf_given = false;
  int window = 0;  // 0: the clock's default
  common::RealtimeOptions realtime;
  int domain = -1;
  bool no_figures = false;
  bool quiet = false;
  bool progress = false;
  std::string log_level = "info";
  double wait_timeout_s = 15.0;
  double step_timeout_s = 2.0;
  std::string transport = "loopback";
  std::string interface_address;
  std::vector<std::string> peers;
  std::string discovery_server = "127.0.0.1:11811";
  bool shm = false;
  bool no_shm = false;
  std::string security;    // --security DIR: DDS Security (docs/security.md)
  bool dashboard = false;  // hil-monitor serve during the run (docs/monitor-dashboard.md)
  int dashboard_port = 0;  // 0: a free port
  double dashboard_linger_s = 0.0;
};

// The nodes hil-run starts unless they are --external, in the order it starts them.
inline constexpr const char* kNodeNames[] = {common::names::kPlant, common::names::kActuator,
                                             common::names::kController};

// Registers hil-run's flags on `app`; `default_scenario` is named in the help. Returns the --rtf
// option (its count() after parsing sets RunOptions::rtf_given).
CLI::Option* add_run_options(CLI::App& app, RunOptions& options,
                             const std::string& default_scenario);

// "%.4g" for people, "%.17g" (exact) for command lines.
std::string format_number(double value, bool exact = false);

// The transport flags every process of the run gets (--domain, --transport, ...).
// `options.security` is the keystore's path as given to the children (already resolved, see
// keystore.hpp).
std::vector<std::string> transport_arguments(const RunOptions& options, int domain);

// The clock's --required: every participant in the barrier (a free-running rig is outside it),
// then the --expect ones.
std::string required_participants(const RunOptions& options);

struct RunPlan {
  std::string run_dir;        // absolute
  std::string scenario_file;  // run_dir/scenario.toml
  int domain = 0;
  std::vector<std::string> transport_args;
  std::set<std::string> external;  // the --external nodes
  // The clock first, then every node that is not external; not started (pid -1).
  std::vector<Child> children;
};

// The plan of a run whose folder is `run_dir` on `domain`, with the programs found in `bin`.
RunPlan make_run_plan(const RunOptions& options, const std::string& run_dir, int domain,
                      const std::string& bin);

// What hil-run prints on stderr for every --external node and every --expect participant: the
// command to start it with ("" if there is none).
std::string external_instructions(const RunPlan& plan, const RunOptions& options,
                                  const std::string& bin);

// The in-process recorder's node options and timing (participant "recorder").
common::NodeOptions recorder_node_options(const RunPlan& plan, const RunOptions& options);
common::NodeTiming recorder_timing(const RunOptions& options);

// The monotonic time by which the whole run must be over: the wait for READY, 30 s of start and
// teardown, and the steps at the pace the options ask for, with margin.
std::int64_t run_deadline_ns(const RunOptions& options, const common::Scenario& scenario,
                             std::int64_t start_ns);

// Deletes the outputs of an earlier run in `dir` (metrics, time series, figures, logs), so a
// failed run never leaves an older run's files looking like its own. Touches the file system.
void remove_previous_outputs(const std::string& dir);

}  // namespace hil::launcher
