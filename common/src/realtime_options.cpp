#include "hil/common/realtime_options.hpp"

#include <algorithm>

#include "hil/common/names.hpp"
#include "hil/common/process.hpp"

namespace hil::common {

bool RealtimeOptions::is_free_running(const std::string& participant) const {
  return std::find(free_running.begin(), free_running.end(), participant) != free_running.end();
}

namespace {
// 0 for soft, N for hard:N (hard = hard:1); -1 if `value` is neither.
long policy_count(const std::string& value) {
  if (value == "soft") return 0;
  if (value == "hard") return 1;
  if (value.rfind("hard:", 0) != 0 || value.size() == 5) return -1;
  const std::string digits = value.substr(5);
  if (digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  const long n = std::stol(digits);
  return n >= 1 ? n : -1;
}

long policy_hard_after(const std::vector<std::string>& policies, const std::string& participant) {
  long hard = 0;
  for (const auto& text : policies) {  // the last one given for a participant counts
    if (text.rfind(participant + "=", 0) == 0) {
      hard = std::max(0L, policy_count(text.substr(participant.size() + 1)));
    }
  }
  return hard;
}

bool policy_hard(const std::vector<std::string>& policies, const std::string& participant) {
  return policy_hard_after(policies, participant) > 0;
}

std::string check_policy(const std::string& text) {
  const auto eq = text.find('=');
  const std::string name = text.substr(0, eq);
  if (eq == std::string::npos || policy_count(text.substr(eq + 1)) < 0) {
    return "expected NAME=soft, NAME=hard or NAME=hard:N (N consecutive, 1 to 999999), got '" +
           text + "'";
  }
  if (name != names::kPlant && name != names::kActuator && name != names::kController &&
      name != names::kRecorder) {
    return "unknown participant '" + name + "' (plant, actuator, controller or recorder)";
  }
  return "";
}
}  // namespace

long RealtimeOptions::hard_after(const std::string& participant) const {
  return policy_hard_after(overrun_policies, participant);
}

bool RealtimeOptions::hard(const std::string& participant) const {
  return policy_hard(overrun_policies, participant);
}

bool RealtimeOptions::stale_hard(const std::string& participant) const {
  return policy_hard(stale_policies, participant);
}

void add_realtime_options(CLI::App& app, RealtimeOptions& options) {
  add_checked_option(app, "--mode", options.mode,
                     "lockstep: tick k after every ack of k-1 (virtual time); realtime: tick k at "
                     "t0 + k dt of the wall clock, overruns counted (docs/realtime.md)",
                     CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--overrun", options.overrun_policies,
                 "real-time mode: NAME=soft (counted, the run goes on; the default), NAME=hard "
                 "(the first overrun aborts the run naming it) or NAME=hard:N (N consecutive "
                 "overruns of NAME abort it: a stall, not a scheduling hiccup), repeatable")
      ->check(check_policy);
  app.add_option("--stale", options.stale_policies,
                 "real-time mode: NAME=soft (a consumer's steps on a stale rig sample are counted "
                 "and reported; the default) or NAME=hard (the first one aborts the run), "
                 "repeatable; the limits are the scenario's watchdog.* keys")
      ->check(check_policy);
  app.add_option("--free-running", options.free_running,
                 "real-time mode: this participant is a rig outside the barrier on its own wall "
                 "clock; its consumers use its latest sample (repeatable)")
      ->check(CLI::IsMember({names::kPlant, names::kActuator, names::kController}));
  add_checked_option(app, "--rt-priority", options.rt_priority,
                     "real-time mode: SCHED_FIFO priority of the clock's ticker (0 = normal)",
                     CLI::Range(0, 99));
  add_checked_option(
      app, "--spin-us", options.spin_us,
      "real-time mode: the clock's ticker sleeps until this long before each deadline "
      "and spins the rest (0 = sleep only)",
      CLI::Range(0, 100000));
}

std::string check_realtime_options(const RealtimeOptions& options, bool rtf_given) {
  if (!options.free_running.empty() && !options.realtime()) {
    return "--free-running needs --mode realtime (a rig on its own wall clock cannot be stepped "
           "in virtual time)";
  }
  if (options.realtime() && rtf_given) {
    return "--rtf paces lockstep mode; --mode realtime runs at the wall clock (leave --rtf out)";
  }
  return "";
}

std::vector<std::string> realtime_arguments(const RealtimeOptions& options) {
  std::vector<std::string> out = {"--mode", options.mode};
  for (const auto& policy : options.overrun_policies) out.insert(out.end(), {"--overrun", policy});
  for (const auto& policy : options.stale_policies) out.insert(out.end(), {"--stale", policy});
  for (const auto& rig : options.free_running) out.insert(out.end(), {"--free-running", rig});
  if (options.rt_priority > 0) {
    out.insert(out.end(), {"--rt-priority", std::to_string(options.rt_priority)});
  }
  if (options.spin_us > 0) out.insert(out.end(), {"--spin-us", std::to_string(options.spin_us)});
  return out;
}

}  // namespace hil::common
