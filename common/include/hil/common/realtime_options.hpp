// The real-time options of a run as command-line flags (hil_process, no DDS): the clock takes
// them, hil-run checks them and passes them on.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace hil::common {

// The real-time options of a run (docs/realtime.md), taken by hil-clock and passed on by hil-run.
struct RealtimeOptions {
  std::string mode = "lockstep";              // lockstep | realtime
  std::vector<std::string> overrun_policies;  // NAME=soft|hard
  std::vector<std::string> stale_policies;    // NAME=soft|hard: a consumer's stale rig input
  std::vector<std::string> free_running;      // rigs outside the barrier
  int rt_priority = 0;                        // SCHED_FIFO priority of the clock's ticker
  int spin_us = 0;  // the ticker sleeps until this long before a deadline, then spins
  bool realtime() const { return mode == "realtime"; }
  bool is_free_running(const std::string& participant) const;
  bool hard(const std::string& participant) const;  // its overrun policy is hard
  // N of its overrun policy hard:N (hard = 1): N consecutive overruns abort the run; 0: soft.
  long hard_after(const std::string& participant) const;
  bool stale_hard(const std::string& participant) const;  // its stale-input policy is hard
};
// Registers --mode, --overrun, --stale, --free-running, --rt-priority and --spin-us (`who` names
// the ticker's owner in the help: "the ticker", "the clock's ticker").
void add_realtime_options(CLI::App& app, RealtimeOptions& options);
// "" if the options hold together, else why not (--free-running needs --mode realtime; --rtf is
// lockstep's pacing).
std::string check_realtime_options(const RealtimeOptions& options, bool rtf_given);
// The same options as hil-clock arguments.
std::vector<std::string> realtime_arguments(const RealtimeOptions& options);

}  // namespace hil::common
