// hil-rig-check while the run goes on and just after: the supervision loop (the participant's pid
// checked, the actuator frozen for item 8, the deadline, ^C) and the wait for the participant's
// end.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "check_parts.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"

namespace hil::rig_check {

using common::monotonic_ns;

// The participant's pid, checked once while it runs (this host only).
void RigCheck::check_pid_once() {
  if (process_.pid_checked) return;
  const auto st = observer_->latest_role_status();
  if (!st || st->host != setup_.local_host) return;
  process_.pid_checked = true;
  process_.status_pid = st->pid;
  if (!alive(st->pid)) {
    process_.pid_note = "no process " + std::to_string(st->pid) + " on this host";
  } else if (process_.child_pid > 0 &&
             ::getpgid(static_cast<pid_t>(st->pid)) != process_.child_pid) {
    process_.pid_note = "pid " + std::to_string(st->pid) +
                        " is not in the process group of the command hil-rig-check started (" +
                        std::to_string(process_.child_pid) + ")";
  } else {
    process_.pid_ok = true;
    process_.pid_note =
        process_.child_pid > 0 ? "a process of the command it started" : "alive on this host";
  }
}

// Item 8: freeze the actuator in mid-run, once the participant's steps reached a third of the run
// (or a third of the run's time has passed since tick 0), and only while the loop keeps up with
// the clock: an actuator already far behind, frozen on top of it, can fall more than the real-time
// data writers' history (kRealtimeDataDepth samples) behind, and then loses commands for good and
// the run fails for the testbench's reason, not the rig's.
void RigCheck::freeze_if_due(std::int64_t now) {
  const std::int64_t tick0 = observer_->start_ns(setup_.dt_ns);
  if (!freeze_wanted_ || freeze_.done || !freeze_.not_done.empty() || tick0 == 0) return;
  const std::int64_t since_tick0 = now - tick0;
  const std::int64_t ticks = since_tick0 / setup_.dt_ns;
  const std::int64_t lag = ticks - observer_->latest_input_step();
  const bool due = observer_->latest_step() >= static_cast<std::int64_t>(freeze_step_) ||
                   since_tick0 > static_cast<std::int64_t>(freeze_step_) * setup_.dt_ns + 100 * kMs;
  const bool too_late = ticks > static_cast<std::int64_t>(2 * setup_.steps / 3);
  if (observer_->stop_ns() != 0) {
    freeze_.not_done = "the run ended before the freeze point";
  } else if (due && lag > kMaxFreezeLag) {
    freeze_.lag_at_stop = std::max(freeze_.lag_at_stop, lag);
    if (too_late) {
      freeze_.not_done =
          "the loop never kept up with the clock from a third to two thirds of "
          "the run (the actuator's outputs up to " +
          std::to_string(freeze_.lag_at_stop) + " periods behind the clock, more than " +
          std::to_string(kMaxFreezeLag) +
          "): frozen on top of that, the actuator could fall more than the " +
          std::to_string(common::kRealtimeDataDepth) +
          " samples of the real-time history behind and lose commands (a load "
          "of this machine, not the rig's)";
    }
  } else if (due) {
    const auto actuator = observer_->actuator_status();
    const auto config = observer_->config();
    if (!actuator || !config || actuator->run_id != config->run_id) {
      freeze_.not_done = "the actuator's status for this run was not seen";
    } else if (actuator->host != setup_.local_host || parent_of(actuator->pid) != hil_run_.pid) {
      freeze_.not_done = "the actuator's pid " + std::to_string(actuator->pid) +
                         " is not a process of this hil-run (pid " + std::to_string(hil_run_.pid) +
                         ")";
    } else {
      freeze_actuator(actuator->pid, lag);
    }
  }
}

// SIGSTOP for --freeze-ms, then SIGCONT; the samples this observer knew it lost before and 100 ms
// after (a loss shows when the next sample arrives).
void RigCheck::freeze_actuator(long actuator_pid, std::int64_t lag) {
  freeze_.actuator_pid = actuator_pid;
  freeze_.step_at_stop = observer_->latest_step();
  freeze_.lag_at_stop = lag;
  freeze_.lost_at_stop = observer_->lost(0);
  freeze_.stop_ns = monotonic_ns();
  frozen_.stop(actuator_pid);
  sleep_until(freeze_.stop_ns + static_cast<std::int64_t>(opt_.freeze_ms) * kMs);
  frozen_.release();
  freeze_.cont_ns = monotonic_ns();
  sleep_until(freeze_.cont_ns + 100 * kMs);
  freeze_.lost_at_cont = observer_->lost(0);
  freeze_.done = true;
  spdlog::info("item 8: actuator pid {} stopped for {} ms from step {} ({} periods behind)",
               freeze_.actuator_pid, static_cast<double>(freeze_.cont_ns - freeze_.stop_ns) * 1e-6,
               freeze_.step_at_stop, freeze_.lag_at_stop);
}

// Supervision, every 5 ms, all bounded: the freeze of item 8, the participant's pid, the end.
int RigCheck::supervise() {
  const double run_s = static_cast<double>(setup_.steps) * static_cast<double>(setup_.dt_ns) * 1e-9;
  const std::int64_t deadline =
      monotonic_ns() + static_cast<std::int64_t>((opt_.wait_timeout_s + 50.0 +
                                                  static_cast<double>(setup_.steps) * 0.005 +
                                                  (setup_.realtime ? run_s * 1.5 : 0.0)) *
                                                 1e9);
  freeze_wanted_ = role_ == Role::kPlant && setup_.free_running;
  if (freeze_wanted_ && run_s < 1.0) freeze_.not_done = "the run is shorter than 1 s";
  freeze_step_ = setup_.steps / 3;
  bool interrupted = false;
  while (hil_run_.running) {
    const std::int64_t now = monotonic_ns();
    launcher::poll(hil_run_);
    if (participant_.running && launcher::poll(participant_)) process_.exited = true;
    if (common::Shutdown::requested()) {
      interrupted = true;
      break;
    }
    if (now > deadline) {
      timed_out_ = true;
      say("the run exceeded its deadline: stopping it");
      break;
    }
    check_pid_once();
    if (process_.child_pid <= 0 && process_.pid_ok && process_.gone_ns == 0 &&
        !alive(process_.status_pid)) {
      process_.gone_ns = now;
    }
    freeze_if_due(now);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (freeze_wanted_ && !freeze_.done && freeze_.not_done.empty()) {
    freeze_.not_done = observer_->start_ns(setup_.dt_ns) == 0
                           ? "the run did not start"
                           : "the run ended before the freeze point";
  }
  if (interrupted || timed_out_) {
    stop_everything();
    if (interrupted) {
      observer_->close();
      launcher::remove_stale_dds_shm(shm_before_);
      say("interrupted: every process stopped; output folder " + out_);
      return common::kExitInterrupted;
    }
  }
  return -1;
}

// After the run: the participant has 5 s from the end to exit (started by hil-rig-check), or 2 s
// to report its end (by hand); then it is stopped.
int RigCheck::wait_for_participant_end() {
  const std::int64_t end_ns = observer_->stop_ns() != 0 ? observer_->stop_ns() : hil_run_.exit_ns;
  auto final_seen = [&] {
    const auto st = observer_->latest_role_status();
    return st && (st->state == hil::STATE_FINISHED || st->state == hil::STATE_ERROR);
  };
  if (participant_.running) {
    const std::int64_t until = std::max(end_ns, monotonic_ns() - kSecond) + 5 * kSecond + 200 * kMs;
    while (participant_.running && monotonic_ns() < until && !common::Shutdown::requested()) {
      if (launcher::poll(participant_)) process_.exited = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (participant_.running) {
      say("the " + opt_.role + " under test was still running 5 s after the end: stopping it");
      launcher::stop_group(participant_, 3 * kSecond, 2 * kSecond);
      process_.exited = !participant_.running;
    }
  } else if (process_.child_pid <= 0) {
    const std::int64_t until = end_ns + 2 * kSecond + 500 * kMs;
    while (!final_seen() && monotonic_ns() < until && !common::Shutdown::requested()) {
      if (process_.pid_ok && process_.gone_ns == 0 && !alive(process_.status_pid)) {
        process_.gone_ns = monotonic_ns();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  if (process_.child_pid > 0) {
    process_.exit_status = participant_.exit_status;
    process_.exit_ns = participant_.exit_ns;
    process_.exit_text = launcher::describe_exit(participant_);
    process_.console_tail = launcher::tail_lines(participant_console_, 3);
  }
  return -1;
}

}  // namespace hil::rig_check
