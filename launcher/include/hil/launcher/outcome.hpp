// hil-run's outcome: why a run failed (the diagnosis hil-run logs and metrics.json's end_reason),
// its exit status, and what hil-run adds to the recorder's metrics.json (docs/metrics.md): the
// "processes" block, the loop's health in real time, the warnings.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include "hil/common/realtime_options.hpp"
#include "hil/launcher/run_plan.hpp"
#include "hil/launcher/supervisor.hpp"
#include "hil/recorder/peer_status.hpp"

namespace hil::launcher {

using Peers = std::map<std::string, recorder::PeerStatus>;

// The recorder in hil-run's process, as the "processes" block reports it.
struct RecorderFacts {
  int status = -1;  // Recorder::run's, -1: not run
  std::string error;
  long pid = 0;
  long max_rss_kb = 0;
  long voluntary_switches = 0;  // hil-run's own threads (the recorder, the supervision)
  long involuntary_switches = 0;
  std::uint64_t rejected = 0;
  nlohmann::json rejected_by_reason = nlohmann::json::object();
  std::uint64_t foreign_writers = 0;
  std::uint64_t incompatible_qos = 0;
};

struct RunOutcome {
  bool complete = false;   // every step recorded
  bool all_ok = false;     // the recorder and every child exited 0
  std::string failure;     // "" if none is known
  std::string end_reason;  // metrics.json: "completed", "interrupted", "failed: ..."
  int exit_status = common::kExitOk;
};

// Who failed and why: the first child (in `exit_order`) that did not exit 0; the clock's reason if
// it ended the run in ERROR (it says why; the first exit only says who went first); an external
// node's own ERROR message; the recorder's error.
std::string diagnose_failure(const std::vector<Child>& children,
                             const std::vector<std::string>& exit_order, const Peers& peers,
                             const std::set<std::string>& external, const RecorderFacts& recorder);

RunOutcome judge_outcome(bool complete, bool interrupted, const std::vector<Child>& children,
                         const std::vector<std::string>& exit_order, const Peers& peers,
                         const std::set<std::string>& external, const RecorderFacts& recorder);

// metrics.json "realtime": the participants' own timing from their last status.
nlohmann::json realtime_metrics(const Peers& peers, const common::RealtimeOptions& realtime);

// The loop's health warnings (real time): a consumer's inputs stale for more than
// watchdog.stale_fraction_warn of its steps, overruns or missed periods not zero.
std::vector<std::string> loop_warnings(const nlohmann::json& metrics, double stale_fraction_warn);

// metrics.json "processes": every child, every external node as last seen, and the recorder.
nlohmann::json processes_json(const std::vector<Child>& children,
                              const std::set<std::string>& external, const Peers& peers,
                              const RecorderFacts& recorder);

// What hil-run adds to the recorder's metrics (mode, realtime, warnings, rates, domain, run id,
// transport, processes). The warnings are logged too.
struct RunFacts {
  std::int64_t launcher_start_ns = 0;
  std::int64_t tick0_ns = 0;  // 0: step 0 never came
  double wall_time_s = 0;
  std::uint64_t steps_done = 0;
  std::uint64_t run_id = 0;
  double stale_fraction_warn = 0;
};
void add_run_metrics(nlohmann::json& metrics, const RunOptions& options, const RunPlan& plan,
                     const std::vector<Child>& children, const Peers& peers,
                     const RecorderFacts& recorder, const RunFacts& facts, spdlog::logger& log);

// A failed run's error lines: the failure, then each failed child's exit and the last lines of
// its log (or of its console output if the log is empty).
void log_failure(const RunOutcome& outcome, const std::vector<Child>& children,
                 const std::string& run_dir, spdlog::logger& log);

}  // namespace hil::launcher
