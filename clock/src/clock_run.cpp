// The clock master's run (clock_core.hpp, docs/lockstep.md): the wait until every participant is
// READY, the start, and the watchdog that supervises the run to its end (pause and resume, pacing,
// the step timeout, the peers' heartbeats), then TICK_STOP and the final state.
#include <spdlog/fmt/fmt.h>

#include "hil/clock/clock_core.hpp"
#include "hil/common/process.hpp"

namespace hil::clock {

namespace {

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

// --- the wait for READY ----------------------------------------------------------------------

// Who the run waits for, in words: the participants missing (not seen, or not READY for a reason
// of their own) first, then those only waiting for their peers. With peers_mutex_ held. Empty if
// everyone (barrier and rigs) is READY for this run. `detailed` adds what each of the waiting ones
// waits for (the log; the abort reason is short).
std::string ClockCore::describe_waiting_locked(bool& error, std::string& error_text,
                                               bool detailed) const {
  std::vector<std::string> missing, waiting_only;
  auto look = [&](const std::string& name, const PeerView& peer, const char* what) {
    if (peer.state == LifecyclePhase::kError && peer.seen_ns != 0) {
      error = true;
      error_text = name + " reported an error: " + peer.message;
      return;
    }
    // A participant that waits only for its peers' endpoints (its status says "waiting for ..."):
    // not a cause of the wait, only waiting with the clock.
    const bool only_waiting = peer.seen_ns != 0 && peer.state == LifecyclePhase::kStarting &&
                              peer.message.rfind("waiting for ", 0) == 0;
    if (peer.seen_ns == 0) {
      // The likeliest cause first (the status message that carries this is at most 511 characters).
      missing.push_back(name + what + " (not seen on domain " +
                        std::to_string(settings_.domain_id) +
                        ": is it started, with this --domain and a transport that reaches "
                        "this one?)");
    } else if (only_waiting) {
      waiting_only.push_back(detailed ? name + " (" + peer.message + ")" : name);
    } else if (peer.state != LifecyclePhase::kReady || peer.run_id != settings_.run_id) {
      missing.push_back(name + what + " (" + common::to_string(peer.state) +
                        (peer.message.empty() ? "" : ": " + peer.message) + ")");
    }
  };
  for (std::size_t i = 0; i < peers_.size(); ++i) look(settings_.required[i], peers_[i], "");
  for (std::size_t i = 0; i < rig_peers_.size(); ++i)
    look(settings_.free_running[i], rig_peers_[i], " (free-running rig)");
  if (missing.empty() && waiting_only.empty()) return "";
  std::string out = missing.empty() ? std::string("their endpoints to match") : join(missing);
  if (!waiting_only.empty()) out += "; only waiting for their peers: " + join(waiting_only);
  return out;
}

bool ClockCore::wait_until_ready() {
  const std::int64_t deadline =
      env_.now_ns() + static_cast<std::int64_t>(settings_.wait_timeout_s * 1e9);
  std::int64_t next_notice = env_.now_ns() + 1'000'000'000;
  auto fail = [&](std::string reason) {
    std::lock_guard<std::mutex> lock(step_mutex_);
    abort_reason_ = std::move(reason);
    return false;
  };
  while (true) {
    if (env_.interrupt_signal() != 0) return fail("interrupted while waiting for the participants");
    std::string waiting, detailed;
    {
      std::lock_guard<std::mutex> lock(peers_mutex_);
      if (!duplicate_.empty()) return fail(duplicate_);
      bool error = false;
      std::string error_text;
      waiting = describe_waiting_locked(error, error_text, false);
      detailed = describe_waiting_locked(error, error_text, true);
      if (error) return fail(error_text);
    }
    if (waiting.empty() && transport_.endpoints_matched()) return true;
    const std::int64_t now = env_.now_ns();
    if (now >= deadline) {
      if (!waiting.empty()) log_->info("waiting for {}", detailed);
      return fail("required participants did not become ready within " +
                  fmt::format("{:g}", settings_.wait_timeout_s) + " s: " +
                  (waiting.empty() ? transport_.matching_summary() : "waiting for " + waiting));
    }
    if (now >= next_notice) {
      log_->info("waiting for {}", waiting.empty() ? transport_.matching_summary() : detailed);
      next_notice = now + 1'000'000'000;
    }
    env_.sleep_for_ns(5'000'000);
  }
}

// --- the run ---------------------------------------------------------------------------------

void ClockCore::start() {
  transport_.set_state(LifecyclePhase::kRunning, "");
  std::lock_guard<std::mutex> lock(step_mutex_);
  start_ns_ = env_.now_ns();
  step_started_ns_ = start_ns_;
  if (settings_.realtime) return;           // the ticker publishes every tick
  publish_tick_locked(TickKind::kStep, 0);  // the start: every participant reads it
  grant_locked();                           // and, with W > 1, the window's first steps
}

int ClockCore::run() {
  if (!wait_until_ready()) return finish_with_error();
  log_->info("all {} participants ready; {} steps of {} ns{}", settings_.required.size(),
             settings_.steps, settings_.dt_ns,
             settings_.rtf > 0 ? " at real-time factor " + fmt::format("{:g}", settings_.rtf)
                               : ", as fast as possible");
  if (!settings_.realtime) log_->info("lockstep grant window: {} step(s)", window_);
  start();
  if (settings_.realtime) {
    ticker_ = std::thread([this] {
      if (ticker_setup_) ticker_setup_();
      run_ticker();
    });
  }
  const int status = supervise();
  stop_ticker_.store(true);
  if (ticker_.joinable()) ticker_.join();
  return status;
}

// The watchdog and, when paced or paused, the ticker. Returns the exit status.
int ClockCore::supervise() {
  while (watch_once()) {
    // Fine-grained while paced (tick deadlines), coarse otherwise.
    env_.sleep_for_ns(settings_.rtf > 0 && !settings_.realtime ? 100'000 : 2'000'000);
  }
  return end_of_run();
}

// One turn of the watchdog: the step's progress, a signal, the peers. False once the run ended
// (finished, or abort_reason_ set).
bool ClockCore::watch_once() {
  {
    std::lock_guard<std::mutex> lock(step_mutex_);
    if (finished_ || !abort_reason_.empty()) return false;
    apply_pause_request_locked();
    if (!advance_step_locked()) return false;
  }
  if (const int signal = env_.interrupt_signal(); signal != 0) {
    std::lock_guard<std::mutex> lock(step_mutex_);
    abort_reason_ = "interrupted by signal " + std::to_string(signal);
    interrupted_ = true;
    return false;
  }
  return !peers_failed();
}

// Pause and resume (SIGUSR1/SIGUSR2 of hil-run, through the environment).
void ClockCore::apply_pause_request_locked() {
  const int request = env_.take_pause_request();
  if (request > 0 && !paused_) {
    paused_ = true;
    publish_tick_locked(TickKind::kPause, current_step_);
    transport_.set_state(LifecyclePhase::kPaused, "");
    log_->info("paused at step {}", current_step_);
  } else if (request < 0 && paused_) {
    paused_ = false;
    publish_tick_locked(TickKind::kResume, current_step_);
    transport_.set_state(LifecyclePhase::kRunning, "");
    log_->info("resumed at step {}", current_step_);
    step_started_ns_ = env_.now_ns();
  }
}

// Real time: the step timeout. Lockstep: the next tick when paced (--rtf), else the step timeout
// naming who has not acknowledged. False with abort_reason_ set on a timeout.
bool ClockCore::advance_step_locked() {
  const auto step_timeout_ns = static_cast<std::int64_t>(settings_.step_timeout_s * 1e9);
  const auto& required = settings_.required;
  const std::int64_t now = env_.now_ns();
  if (settings_.realtime) {
    if (!paused_ && now - step_started_ns_ > step_timeout_ns) {
      abort_reason_ = "step " + std::to_string(completed_ + 1) + " not completed within " +
                      fmt::format("{:g}", settings_.step_timeout_s) +
                      " s: " + required[blocking_participant_locked()] + " has not finished it";
      return false;
    }
  } else if (step_complete_ && !paused_) {
    const std::uint64_t next = current_step_ + 1;
    const std::int64_t due =
        settings_.rtf > 0
            ? start_ns_ +
                  static_cast<std::int64_t>(static_cast<double>(next) *
                                            static_cast<double>(settings_.dt_ns) / settings_.rtf)
            : now;
    if (now >= due) publish_tick_locked(TickKind::kStep, next);
  } else if (!paused_ && completed_ < static_cast<std::int64_t>(current_step_) &&
             now - step_started_ns_ > step_timeout_ns) {
    std::vector<std::string> missing;
    for (const auto& name : acknowledging_) {
      if (last_acked_[index_.at(name)] <= completed_) missing.push_back(name);
    }
    abort_reason_ = "step " + std::to_string(completed_ + 1) + " not completed within " +
                    fmt::format("{:g}", settings_.step_timeout_s) + " s: no acknowledgement from " +
                    join(missing);
    return false;
  }
  return true;
}

// The peers' heartbeats: an error, a lost peer (the one silent the longest), a hard stale input,
// a second participant of a role. True with abort_reason_ set if one ends the run.
bool ClockCore::peers_failed() {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  const std::int64_t now = env_.now_ns();
  std::string reason = duplicate_;
  // A dead peer can stall the others' heartbeat writes: name the one silent the longest. The
  // free-running rigs are watched the same way: a rig that dies fails the run.
  const PeerView* stalest = nullptr;
  std::string stalest_name;
  auto look = [&](const std::string& name, const PeerView& peer, bool rig) {
    if (peer.state == LifecyclePhase::kError && reason.empty()) {
      reason = name + (rig ? " (free-running rig)" : "") + " reported an error: " + peer.message;
    } else if (now - peer.seen_ns > settings_.peer_lost_ns &&
               (stalest == nullptr || peer.seen_ns < stalest->seen_ns)) {
      stalest = &peer;
      stalest_name = name + (rig ? " (free-running rig)" : "");
    }
    if (reason.empty() && peer.stale_inputs > 0 && settings_.stale_hard.count(name) != 0u) {
      reason = name + " used a stale input at " + std::to_string(peer.stale_inputs) +
               " step(s) (older than " + std::to_string(peer.input_max_age_ns / 1000) +
               " us; stale policy hard)";
    }
  };
  for (std::size_t i = 0; i < peers_.size(); ++i) look(settings_.required[i], peers_[i], false);
  for (std::size_t i = 0; i < rig_peers_.size(); ++i)
    look(settings_.free_running[i], rig_peers_[i], true);
  if (reason.empty() && stalest != nullptr) {
    reason = stalest_name + " lost: no heartbeat for " +
             std::to_string((now - stalest->seen_ns) / 1'000'000) + " ms (pid " +
             std::to_string(stalest->pid) + " on " + stalest->host + ")";
  }
  if (reason.empty()) return false;
  std::lock_guard<std::mutex> step_lock(step_mutex_);
  if (finished_) return false;  // the run ended first: the next turn sees finished_
  abort_reason_ = reason;
  return true;
}

// After the watchdog: TICK_STOP and the final state; a completed run logs its timing and waits a
// bounded moment for the participants to see the stop.
int ClockCore::end_of_run() {
  std::unique_lock<std::mutex> lock(step_mutex_);
  if (!abort_reason_.empty()) {
    log_->error("run aborted at step {}: {}", current_step_, abort_reason_);
    publish_tick_locked(TickKind::kStop, current_step_);
    transport_.set_state(LifecyclePhase::kError, abort_reason_);
    return interrupted_ ? common::kExitInterrupted : common::kExitFailure;
  }
  const double wall_s = static_cast<double>(env_.now_ns() - start_ns_) * 1e-9;
  log_->info("run complete: {} steps in {:.3f} s ({:.0f} steps/s)", settings_.steps, wall_s,
             static_cast<double>(settings_.steps) / wall_s);
  if (settings_.realtime) {
    // The last step's deadline (tick `steps`) is checked by the ticker; let it pass.
    if (ticker_.joinable()) {
      lock.unlock();
      ticker_.join();
      lock.lock();
    }
    const auto jitter = tick_jitter_.stats();
    std::uint64_t total = 0;
    {
      std::lock_guard<std::mutex> timing_lock(timing_mutex_);
      total = total_overruns_;
    }
    log_->info("real time: {} overruns ({}); tick jitter p50 {} us, p99 {} us, max {} us", total,
               describe_overruns(), jitter.p50_ns / 1000, jitter.p99_ns / 1000,
               jitter.max_ns / 1000);
  }
  publish_tick_locked(TickKind::kStop, current_step_);
  transport_.set_state(LifecyclePhase::kFinished, "");
  lock.unlock();
  // Give the participants a bounded moment to see TICK_STOP before this participant disappears.
  const std::int64_t deadline = env_.now_ns() + 3'000'000'000;
  while (env_.now_ns() < deadline) {
    bool all = true;
    {
      std::lock_guard<std::mutex> peers_lock(peers_mutex_);
      for (const auto& peer : peers_) all = all && peer.state == LifecyclePhase::kFinished;
    }
    if (all) return common::kExitOk;
    env_.sleep_for_ns(5'000'000);
  }
  log_->warn("not every participant reported FINISHED within 3 s of the stop");
  return common::kExitOk;
}

int ClockCore::finish_with_error() {
  std::string reason;
  {
    std::lock_guard<std::mutex> lock(step_mutex_);
    reason = abort_reason_;
    log_->error("{}", reason);
    publish_tick_locked(TickKind::kStop, 0);
  }
  transport_.set_state(LifecyclePhase::kError, reason);
  return env_.interrupt_signal() != 0 ? common::kExitInterrupted : common::kExitFailure;
}

}  // namespace hil::clock
