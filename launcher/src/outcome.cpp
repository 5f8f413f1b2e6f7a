#include "hil/launcher/outcome.hpp"

#include <algorithm>
#include <cstdio>

#include "hil/common/lifecycle.hpp"
#include "hil/common/timing.hpp"

namespace hil::launcher {

std::string diagnose_failure(const std::vector<Child>& children,
                             const std::vector<std::string>& exit_order, const Peers& peers,
                             const std::set<std::string>& external, const RecorderFacts& recorder) {
  std::string failure;
  for (const auto& name : exit_order) {
    const auto& child = *std::find_if(children.begin(), children.end(),
                                      [&](const Child& c) { return c.name == name; });
    if (child.exit_status != 0) {
      failure = name + " " + describe_exit(child);
      break;
    }
  }
  const auto clock_peer = peers.find(common::names::kClock);
  if (clock_peer != peers.end() && !clock_peer->second.message.empty() &&
      clock_peer->second.state == hil::STATE_ERROR) {
    // The clock's reason says why the run ended; the first exit only says who went first.
    failure = std::string("clock: ") + clock_peer->second.message +
              (failure.empty() ? "" : "; first exit: " + failure);
  }
  for (const auto& [name, peer] : peers) {
    if (name != common::names::kClock && external.count(name) != 0 &&
        peer.state == hil::STATE_ERROR && !peer.message.empty()) {
      failure += (failure.empty() ? "" : "; ") + name + ": " + peer.message;
    }
  }
  if (recorder.status != common::kExitOk && !recorder.error.empty()) {
    failure += (failure.empty() ? "" : "; ") + std::string("recorder: ") + recorder.error;
  }
  return failure;
}

RunOutcome judge_outcome(bool complete, bool interrupted, const std::vector<Child>& children,
                         const std::vector<std::string>& exit_order, const Peers& peers,
                         const std::set<std::string>& external, const RecorderFacts& recorder) {
  RunOutcome out;
  out.complete = complete;
  out.all_ok = recorder.status == common::kExitOk;
  for (const auto& child : children) out.all_ok = out.all_ok && child.exit_status == 0;
  out.failure = diagnose_failure(children, exit_order, peers, external, recorder);
  if (complete)
    out.end_reason = "completed";
  else if (interrupted)
    out.end_reason = "interrupted";
  else
    out.end_reason =
        "failed: " + (out.failure.empty() ? std::string("the run ended early") : out.failure);
  if (interrupted)
    out.exit_status = common::kExitInterrupted;
  else if (!complete || !out.all_ok)
    out.exit_status = common::kExitFailure;
  return out;
}

namespace {

nlohmann::json timing_json(const hil::TimingSummary& t) {
  nlohmann::json counts = nlohmann::json::array();
  for (const auto c : t.histogram()) counts.push_back(c);
  return {{"count", t.count()},
          {"p50", t.p50_ns()},
          {"p99", t.p99_ns()},
          {"max", t.max_ns()},
          {"histogram", counts}};
}

// "overrun_policy": every participant's policy, "soft", "hard" or "hard:N".
nlohmann::json overrun_policy(const common::RealtimeOptions& realtime) {
  nlohmann::json policy = nlohmann::json::object();
  for (const char* name : {common::names::kPlant, common::names::kActuator,
                           common::names::kController, common::names::kRecorder}) {
    policy[name] = "soft";
  }
  for (auto& [name, value] : policy.items()) {
    if (realtime.hard(name)) {
      const long after = realtime.hard_after(name);
      value = after > 1 ? "hard:" + std::to_string(after) : std::string("hard");
    }
  }
  return policy;
}

// The watchdog of every consumer of a latest-sample input: its steps on a stale sample.
nlohmann::json stale_inputs(const Peers& peers) {
  nlohmann::json stale = nlohmann::json::object();
  for (const auto& [name, peer] : peers) {
    if (peer.input_max_age_ns <= 0 || peer.input_age.count() == 0) continue;
    const auto steps = peer.input_age.count();
    stale[name] = {
        {"steps", steps},
        {"stale", peer.stale_inputs},
        {"fraction", static_cast<double>(peer.stale_inputs) / static_cast<double>(steps)},
        {"max_age_ns", peer.input_max_age_ns}};
  }
  return stale;
}

}  // namespace

nlohmann::json realtime_metrics(const Peers& peers, const common::RealtimeOptions& realtime) {
  nlohmann::json out;
  nlohmann::json edges = nlohmann::json::array();
  for (const auto e : common::kCoarseEdgesUs) edges.push_back(e);
  out["histogram_upper_edges_us"] = edges;  // the last bin is everything above the last edge
  out["overrun_policy"] = overrun_policy(realtime);
  out["free_running"] = realtime.free_running;
  nlohmann::json overruns = nlohmann::json::object();
  const auto clock = peers.find(common::names::kClock);
  if (clock != peers.end()) {
    overruns["total"] = clock->second.overruns;
    for (const auto& [name, count] : clock->second.overruns_by_participant) overruns[name] = count;
    out["tick_jitter_ns"] = timing_json(clock->second.tick_jitter);
  } else {
    overruns["total"] = nullptr;
    out["tick_jitter_ns"] = nullptr;
  }
  out["overruns"] = overruns;
  const auto plant = peers.find(common::names::kPlant);
  out["state_to_delta_ns"] = plant != peers.end() && plant->second.state_to_delta.count() > 0
                                 ? timing_json(plant->second.state_to_delta)
                                 : nlohmann::json(nullptr);
  nlohmann::json compute = nlohmann::json::object(), age = nlohmann::json::object(),
                 rig_overruns = nlohmann::json::object();
  for (const auto& [name, peer] : peers) {
    if (name == common::names::kClock) continue;
    if (peer.compute.count() > 0) compute[name] = timing_json(peer.compute);
    if (peer.input_age.count() > 0) age[name] = timing_json(peer.input_age);
    if (peer.mode == hil::MODE_FREE_RUNNING) rig_overruns[name] = peer.overruns;
  }
  out["compute_ns"] = compute;
  out["input_age_ns"] = age;
  out["rig_missed_periods"] = rig_overruns;
  out["stale_inputs"] = stale_inputs(peers);
  return out;
}

std::vector<std::string> loop_warnings(const nlohmann::json& m, double stale_fraction_warn) {
  std::vector<std::string> out;
  if (!m.contains("realtime")) return out;
  const auto& rt = m["realtime"];
  for (const auto& [name, s] : rt["stale_inputs"].items()) {
    const double fraction = s["fraction"].get<double>();
    if (fraction > stale_fraction_warn) {
      char text[256];
      std::snprintf(
          text, sizeof text,
          "%s used a stale input at %.2f%% of its steps (%llu of %llu older than %.3g ms; "
          "watchdog.stale_fraction_warn %.3g%%)",
          name.c_str(), 100.0 * fraction,
          static_cast<unsigned long long>(s["stale"].get<std::uint64_t>()),
          static_cast<unsigned long long>(s["steps"].get<std::uint64_t>()),
          static_cast<double>(s["max_age_ns"].get<std::int64_t>()) * 1e-6,
          100.0 * stale_fraction_warn);
      out.emplace_back(text);
    }
  }
  if (rt["overruns"].contains("total") && rt["overruns"]["total"].is_number() &&
      rt["overruns"]["total"].get<std::uint64_t>() > 0) {
    out.push_back(std::to_string(rt["overruns"]["total"].get<std::uint64_t>()) +
                  " overrun(s): steps not finished when the next tick was due");
  }
  for (const auto& [name, missed] : rt["rig_missed_periods"].items()) {
    if (missed.get<std::uint64_t>() > 0) {
      out.push_back(name + " (free-running) missed " + std::to_string(missed.get<std::uint64_t>()) +
                    " of its own periods");
    }
  }
  return out;
}

namespace {

// The counters every process's entry has, from its last status (null if it was never seen).
// By reason: docs/topics.md, "Checks on every sample".
void add_status_counters(nlohmann::json& entry, const Peers& peers, const std::string& name) {
  const auto it = peers.find(name);
  if (it == peers.end()) {
    for (const char* key :
         {"rejected_samples", "rejected_by_reason", "foreign_writers", "incompatible_qos"}) {
      entry[key] = nullptr;
    }
    return;
  }
  nlohmann::json reasons = nlohmann::json::object();
  for (const auto& [reason, count] : it->second.rejected_by_reason) reasons[reason] = count;
  entry["rejected_samples"] = it->second.rejected;
  entry["rejected_by_reason"] = reasons;
  entry["foreign_writers"] = it->second.foreign_writers;
  entry["incompatible_qos"] = it->second.incompatible_qos;
}

}  // namespace

nlohmann::json processes_json(const std::vector<Child>& children,
                              const std::set<std::string>& external, const Peers& peers,
                              const RecorderFacts& recorder) {
  nlohmann::json processes = nlohmann::json::object();
  for (const auto& child : children) {
    nlohmann::json entry = {{"pid", child.pid},
                            {"external", false},
                            {"exit_status", child.exit_status},
                            {"exit", describe_exit(child)},
                            {"max_rss_kb", child.max_rss_kb},
                            {"voluntary_switches", child.voluntary_switches},
                            {"involuntary_switches", child.involuntary_switches},
                            {"exit_unix_ns", child.exit_unix_ns},
                            {"log", child.name + ".log"}};
    add_status_counters(entry, peers, child.name);
    processes[child.name] = entry;
  }
  for (const char* name : kNodeNames) {
    if (external.count(name) == 0) continue;
    const auto it = peers.find(name);
    const bool seen = it != peers.end();
    nlohmann::json entry = {
        {"pid", seen ? nlohmann::json(it->second.pid) : nlohmann::json(nullptr)},
        {"host", seen ? nlohmann::json(it->second.host) : nlohmann::json(nullptr)},
        {"external", true},
        {"exit_status", nullptr},
        {"exit", seen ? std::string("external, last ") +
                            common::lifecycle_state_name(static_cast<long>(it->second.state))
                      : "external, never seen"},
        {"max_rss_kb", nullptr},
        {"log", nullptr}};
    add_status_counters(entry, peers, name);
    processes[name] = entry;
  }
  processes[common::names::kRecorder] = {
      {"pid", recorder.pid},
      {"external", false},
      {"exit_status", recorder.status},
      {"exit", "exit " + std::to_string(recorder.status) + " (in hil-run)"},
      {"max_rss_kb", recorder.max_rss_kb},
      {"voluntary_switches", recorder.voluntary_switches},
      {"involuntary_switches", recorder.involuntary_switches},
      {"rejected_samples", recorder.rejected},
      {"rejected_by_reason", recorder.rejected_by_reason},
      {"foreign_writers", recorder.foreign_writers},
      {"incompatible_qos", recorder.incompatible_qos},
      {"log", "recorder.log"}};
  return processes;
}

void add_run_metrics(nlohmann::json& m, const RunOptions& opt, const RunPlan& plan,
                     const std::vector<Child>& children, const Peers& peers,
                     const RecorderFacts& recorder, const RunFacts& facts, spdlog::logger& log) {
  m["mode"] = "distributed";
  m["clock_mode"] = opt.realtime.mode;
  if (opt.realtime.realtime()) {
    m["realtime"] = realtime_metrics(peers, opt.realtime);
    m["overruns"] = m["realtime"]["overruns"]["total"];
  }
  nlohmann::json warnings = nlohmann::json::array();
  for (const auto& w : loop_warnings(m, facts.stale_fraction_warn)) {
    log.warn("{}", w);
    warnings.push_back(w);
  }
  m["warnings"] = warnings;
  m["steps_per_s"] = facts.wall_time_s > 0
                         ? nlohmann::json(static_cast<double>(facts.steps_done) / facts.wall_time_s)
                         : nlohmann::json(nullptr);
  m["startup_s"] =
      facts.tick0_ns != 0
          ? nlohmann::json(static_cast<double>(facts.tick0_ns - facts.launcher_start_ns) * 1e-9)
          : nlohmann::json(nullptr);
  m["domain_id"] = plan.domain;
  m["run_id"] = facts.run_id;
  m["transport"] =
      opt.transport +
      (opt.transport == "loopback" ? (opt.shm && !opt.no_shm ? " (shm+udp)" : " (udp)") : "");
  m["processes"] = processes_json(children, plan.external, peers, recorder);
}

void log_failure(const RunOutcome& outcome, const std::vector<Child>& children,
                 const std::string& run_dir, spdlog::logger& log) {
  log.error("the run failed: {}", outcome.failure.empty() ? outcome.end_reason : outcome.failure);
  for (const auto& child : children) {
    if (child.exit_status == 0) continue;
    std::string tail = tail_lines(run_dir + "/" + child.name + ".log", 6);
    if (tail.empty()) tail = tail_lines(child.console_path, 6);
    log.error("{}: {}; last lines of {}.log:\n{}", child.name, describe_exit(child), child.name,
              tail);
  }
}

}  // namespace hil::launcher
