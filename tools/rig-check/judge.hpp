// The contract items of hil-rig-check (docs/rig-check.md), judged from what was observed
// (observation.hpp), what the processes did, and the run folder. Pure: no DDS, no clock, no I/O.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "observation.hpp"

namespace hil::rig_check {

struct CheckSetup {
  Role role = Role::kPlant;
  bool realtime = false;
  bool free_running = false;
  int domain = 0;
  std::int64_t dt_ns = 0;  // the scenario's
  std::uint64_t steps = 0;
  double rig_silence_s = 0.5;  // scenario watchdog.rig_silence_s
  double wait_timeout_s = 15.0;
  bool started_participant = false;  // hil-rig-check started the command
  std::string local_host;
};

// The participant's process, as hil-rig-check knows it.
struct ProcessFacts {
  long child_pid = -1;  // the command it started (also its process group), -1: started by hand
  bool exited = false;
  int exit_status = -1;   // exit code, or 128 + signal
  std::string exit_text;  // "exit 0", "killed by SIGKILL"
  std::int64_t exit_ns = 0;
  // The pid its status names: checked while it ran (hil-rig-check's host only).
  long status_pid = 0;
  bool pid_checked = false;  // the host was this one and the pid was looked at
  bool pid_ok = false;       // alive, and in the started command's process group (if started)
  std::string pid_note;
  std::int64_t gone_ns = 0;  // a hand-started local participant: when its pid was gone
  std::string console_tail;  // the last lines of the started command's output
};

// Item 8: the actuator stopped (SIGSTOP) and continued (SIGCONT) in mid-run.
struct FreezeFacts {
  bool done = false;
  std::string not_done;  // why not, if not done
  long actuator_pid = 0;
  std::int64_t stop_ns = 0, cont_ns = 0;
  std::int64_t step_at_stop = -1;  // the latest step of the participant seen at SIGSTOP
  std::uint64_t lost_at_stop = 0, lost_at_cont = 0;  // samples this observer knew it lost
  std::int64_t lag_at_stop = 0;  // periods the actuator's outputs were behind the clock then
};

// The run folder and hil-run.
struct RunFacts {
  int hil_run_exit = -1;
  std::int64_t hil_run_exit_ns = 0;
  bool metrics_found = false;
  nlohmann::json metrics;
  std::string hil_run_error;  // hil-run's "the run failed: ..." line, if any
  // timeseries.csv, the role's columns (the recorder's rows, reliable)
  bool series_found = false;
  std::uint64_t rows = 0;
  bool rows_in_step_order = true;  // row i has step i
  std::uint64_t row_violations = 0;
  std::string first_row_violation;
  std::map<std::string, double> max_abs_deg;  // column -> max |value| in deg (or deg/s)
  // Consumers' logs: per consumer, how many "rejected <its topic> sample" lines, and the first.
  std::map<std::string, std::uint64_t> rejected_lines;
  std::map<std::string, std::string> first_rejected_line;
  std::string actuator_safe_line;  // "safe state: delta ... sent as step N" from actuator.log
};

enum class Result { kPass, kFail, kSkip };
const char* to_string(Result result);

struct Item {
  int number = 0;
  std::string key;  // discovery, heartbeat, qos, stamps, ranges, rate, stop, stale_input,
                    // safe_state, run
  Result result = Result::kSkip;
  std::string reason;
  nlohmann::json numbers = nlohmann::json::object();
};

// The consumers of the role's data topics in a run (their rejected samples are its).
std::vector<std::string> consumers_of(Role role);

std::vector<Item> judge(const CheckSetup& setup, const Observation& seen,
                        const ProcessFacts& process, const FreezeFacts& freeze,
                        const RunFacts& run);

}  // namespace hil::rig_check
