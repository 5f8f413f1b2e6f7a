// The clock master's logic (clock_core.hpp; the protocol is docs/lockstep.md and docs/realtime.md):
// its setup (who acknowledges, the causal chain), its inputs (statuses and acks), the lockstep
// grants and the publication of ticks. The real-time ticker and its overrun attribution are in
// clock_realtime.cpp, the wait for READY and the run's watchdog in clock_run.cpp.
#include "hil/clock/clock_core.hpp"

#include <algorithm>
#include <limits>

#include "hil/common/names.hpp"

namespace hil::clock {

namespace {

using common::names::kActuator;
using common::names::kController;
using common::names::kPlant;
using common::names::kRecorder;

std::string writer_of(const StepAckSample& ack) {
  return ack.writer ? ack.writer() : "?";
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

ClockCore::ClockCore(ClockSettings settings, ClockTransport& transport,
                     ClockEnvironment& environment, std::shared_ptr<spdlog::logger> log,
                     std::function<void()> ticker_setup)
    : settings_(std::move(settings)),
      transport_(transport),
      env_(environment),
      log_(std::move(log)),
      ticker_setup_(std::move(ticker_setup)) {
  const auto& required = settings_.required;
  for (std::size_t i = 0; i < required.size(); ++i) index_[required[i]] = i;
  for (std::size_t i = 0; i < settings_.free_running.size(); ++i)
    rig_index_[settings_.free_running[i]] = i;
  rig_peers_.resize(settings_.free_running.size());
  window_ =
      (settings_.realtime || settings_.rtf > 0) ? 1 : std::max<std::int64_t>(1, settings_.window);
  // Acks come from the ends of the step's causal chain (docs/lockstep.md): the plant (its ack of
  // k follows u_k and delta_k) and the recorders (hil-run's, and any extra participant such as
  // hil-monitor record --barrier: nothing else follows from their completion); without a plant
  // in the barrier, from everyone. With a window (W >= 2) and hil-run's recorder in the barrier,
  // not from the plant either: the recorder acks k once it also holds state k + 1, which says the
  // plant finished k, so the plant's ack would tell the clock nothing new (one delivery and one
  // clock wake-up less per step; with W = 1 the plant's own ack is the shorter path to the next
  // tick). Real time: everyone, so the clock can tell who overran.
  for (const auto& name : required) {
    if (name != kActuator && name != kController) acknowledging_.push_back(name);
  }
  if (settings_.realtime || !contains(acknowledging_, kPlant)) {
    acknowledging_ = required;
  } else if (window_ >= 2 && contains(required, kRecorder)) {
    acknowledging_.erase(std::find(acknowledging_.begin(), acknowledging_.end(), kPlant));
  }
  for (const auto& name : acknowledging_) acknowledging_index_.push_back(index_.at(name));
  peers_.resize(required.size());
  last_acked_.assign(required.size(), -1);
  ack_arrivals_.assign(required.size(), std::vector<AckArrival>(kAckHistory));
  tick_records_.assign(kAckHistory, TickRecord{});
  // One more slot than participants: the clock's own, for a tick it published late.
  overruns_.assign(required.size() + 1, 0);
  overrun_streak_.assign(required.size() + 1, 0);
  streak_start_.assign(required.size() + 1, 0);
  chain_ = causal_chain();
}

ClockCore::~ClockCore() {
  stop_ticker_.store(true);
  if (ticker_.joinable()) ticker_.join();
}

long ClockCore::hard_after(const std::string& name) const {
  const auto it = settings_.hard_after.find(name);
  return it == settings_.hard_after.end() ? 0 : it->second;
}

std::string ClockCore::abort_reason() const {
  std::lock_guard<std::mutex> lock(step_mutex_);
  return abort_reason_;
}

// --- inputs ---------------------------------------------------------------------------------

void ClockCore::on_status(const PeerStatus& s) {
  const std::int64_t now = env_.now_ns();
  std::lock_guard<std::mutex> lock(peers_mutex_);
  PeerView* found = nullptr;
  if (const auto it = index_.find(s.name); it != index_.end()) {
    found = &peers_[it->second];
  } else if (const auto rig = rig_index_.find(s.name); rig != rig_index_.end()) {
    found = &rig_peers_[rig->second];
  } else {
    return;
  }
  PeerView& peer = *found;
  // A status of another run (a stale process on this domain) is ignored, except errors before a
  // participant accepted any run (a refused configuration has run id 0).
  if (s.run_id != settings_.run_id && s.run_id != 0) return;
  // Two processes in one role of this run (a forgotten simulated plant next to the rig, a plant
  // started twice): refused, naming both. Both took this run's configuration, so both would feed
  // its consumers.
  // Another participant than the one first seen in this role: another GUID prefix (another DDS
  // participant, even with a forged pid), or another process.
  const bool other_process =
      peer.pid != 0 && (peer.prefix != s.prefix || peer.pid != s.pid || peer.host != s.host);
  if (other_process && peer.run_id == settings_.run_id) {
    // Of this run, or about to take it: a process that has accepted no configuration yet (run id
    // 0, STARTING) takes this one, the durable RunConfig, as soon as it reads it.
    if ((s.run_id == settings_.run_id || (s.run_id == 0 && s.state == LifecyclePhase::kStarting)) &&
        duplicate_.empty()) {
      duplicate_ = "two participants named " + s.name + " in this run: pid " +
                   std::to_string(peer.pid) + " on " + peer.host + " (participant " +
                   common::to_string(peer.prefix) + ") and pid " + std::to_string(s.pid) + " on " +
                   s.host + " (participant " + common::to_string(s.prefix) + ") (stop one of them)";
    }
    return;  // the first one of this run stays the one watched
  }
  peer.prefix = s.prefix;
  peer.stale_inputs = s.stale_inputs;
  peer.input_max_age_ns = s.input_max_age_ns;
  peer.seen_ns = now;
  peer.state = s.state;
  peer.run_id = s.run_id;
  peer.message = s.message;
  peer.host = s.host;
  peer.pid = s.pid;
}

void ClockCore::reject_ack(const StepAckSample& ack, common::RejectReason reason,
                           const std::function<std::string()>& why) {
  if (!rejections_.count(common::topics::kAck, ack.guid, reason)) return;
  log_->warn(
      "rejected {} sample from writer {}: {} ({}; more of this kind are counted in the "
      "once-a-second summary)",
      common::topics::kAck, writer_of(ack), why(), common::to_string(reason));
}

void ClockCore::on_ack(const StepAckSample& a, std::int64_t arrived_ns) {
  if (a.run_id != settings_.run_id) {
    reject_ack(a, common::RejectReason::kOtherRun, [&] {
      return "run " + std::to_string(a.run_id) + ", expected " + std::to_string(settings_.run_id);
    });
    return;
  }
  const auto it = index_.find(a.participant);
  if (it == index_.end()) return;
  {
    // Only the participant whose status made it the run's `participant` acknowledges for it: an
    // ack that names it from another DDS participant is foreign (a forged or stray ack would
    // complete steps nobody computed).
    std::lock_guard<std::mutex> lock(peers_mutex_);
    const PeerView& peer = peers_[it->second];
    if (peer.pid == 0 || peer.prefix != a.prefix) {
      reject_ack(a, common::RejectReason::kForeignWriter, [&] {
        return "an ack naming " + a.participant + " from participant " +
               common::to_string(a.prefix) + ", which is not the run's " + a.participant;
      });
      return;
    }
  }
  std::lock_guard<std::mutex> lock(step_mutex_);
  if (settings_.realtime) {
    on_realtime_ack_locked(it->second, a, arrived_ns);
  } else {
    on_lockstep_ack_locked(it->second, a);
  }
}

// Lockstep: each acknowledging participant acknowledges the steps granted to it in order; a step
// is complete when all have. Completing steps moves the window (grant_locked).
void ClockCore::on_lockstep_ack_locked(std::size_t who, const StepAckSample& a) {
  if (finished_) return;
  const auto step = static_cast<std::int64_t>(a.step);
  if (step <= last_acked_[who] || step > static_cast<std::int64_t>(current_step_)) {
    reject_ack(a, common::RejectReason::kStep, [&] {
      return "from " + a.participant + ": step " + std::to_string(step) + ", expected " +
             std::to_string(last_acked_[who] + 1) + ".." + std::to_string(current_step_);
    });
    return;
  }
  if (!a.ok) {
    abort_reason_ = a.participant + " could not compute step " + std::to_string(step);
    return;
  }
  last_acked_[who] = step;
  const std::int64_t done = completed_step_locked();
  if (done <= completed_) return;
  completed_ = done;
  step_started_ns_ = env_.now_ns();  // the step timeout counts from the last progress
  if (completed_ + 1 >= static_cast<std::int64_t>(settings_.steps)) {
    finished_ = true;
    return;
  }
  if (paused_ || settings_.rtf > 0) {
    // The supervisor publishes the next tick (pacing: one step per deadline; or the resume).
    step_complete_ = completed_ == static_cast<std::int64_t>(current_step_);
    return;
  }
  grant_locked();  // as fast as possible: from this thread
}

// Lockstep, as fast as possible: grant through completed + W once at most W/2 granted steps are
// still outstanding (W = 1: the next step as soon as the last one completed, one tick per step;
// W = 4: a tick every other step). A tick TICK_STEP k grants every step up to k: the nodes compute
// step k once they hold tick j >= k and their inputs stamped k (docs/lockstep.md).
void ClockCore::grant_locked() {
  if (settings_.realtime || settings_.rtf > 0 || paused_) return;
  const auto granted = static_cast<std::int64_t>(current_step_);
  if (granted - completed_ > window_ / 2) return;
  const std::int64_t next =
      std::min<std::int64_t>(completed_ + window_, static_cast<std::int64_t>(settings_.steps) - 1);
  if (next > granted) publish_tick_locked(TickKind::kStep, static_cast<std::uint64_t>(next));
}

// Real time: acks of several steps may be outstanding (the chain slips behind the ticks after an
// overrun and catches up); each participant's acks come in step order.
void ClockCore::on_realtime_ack_locked(std::size_t who, const StepAckSample& a,
                                       std::int64_t arrived_ns) {
  const auto step = static_cast<std::int64_t>(a.step);
  if (finished_) return;
  if (step <= last_acked_[who] || step >= static_cast<std::int64_t>(settings_.steps)) {
    reject_ack(a, common::RejectReason::kStep, [&] {
      return "from " + a.participant + ": step " + std::to_string(step) + " after step " +
             std::to_string(last_acked_[who]);
    });
    return;
  }
  if (!a.ok) {
    abort_reason_ = a.participant + " could not compute step " + std::to_string(step);
    return;
  }
  last_acked_[who] = step;
  ack_arrivals_[who][static_cast<std::size_t>(step) % kAckHistory] = {step, arrived_ns};
  const std::int64_t done = completed_step_locked();
  if (done > completed_) {
    completed_ = done;
    step_started_ns_ = env_.now_ns();  // the watchdog: progress was made
  }
  if (completed_ + 1 >= static_cast<std::int64_t>(settings_.steps)) finished_ = true;
}

// The last step every acknowledging participant finished (-1: none).
std::int64_t ClockCore::completed_step_locked() const {
  std::int64_t done = std::numeric_limits<std::int64_t>::max();
  for (const std::size_t i : acknowledging_index_) done = std::min(done, last_acked_[i]);
  return done;
}

// The order in which the participants in the barrier do their part of a step, from the tick
// (docs/realtime.md): controller, actuator, plant; with a free-running actuator the plant publishes
// state k on tick k before the controller computes u_k. The recorder comes last.
std::vector<std::size_t> ClockCore::causal_chain() const {
  const bool rig_actuator = contains(settings_.free_running, kActuator);
  const std::vector<std::string> order =
      rig_actuator ? std::vector<std::string>{kPlant, kController, kRecorder}
                   : std::vector<std::string>{kController, kActuator, kPlant, kRecorder};
  std::vector<std::size_t> chain;
  for (const auto& name : order) {
    if (index_.count(name) != 0u) chain.push_back(index_.at(name));
  }
  // Extra participants (hil-run --expect) come after the recorder: like it, they consume the
  // step's samples and hold nothing anyone else waits for.
  for (std::size_t i = 0; i < settings_.required.size(); ++i) {
    if (!contains(order, settings_.required[i])) chain.push_back(i);
  }
  return chain;
}

// With step_mutex_ held.
void ClockCore::publish_tick_locked(TickKind kind, std::uint64_t step) {
  if (kind == TickKind::kStep) {
    current_step_ = step;
    step_complete_ = false;
    if (!settings_.realtime) step_started_ns_ = env_.now_ns();  // real time: reset on progress
    last_step_.store(step);
  }
  transport_.publish_tick(kind, step, kind == TickKind::kStop && !abort_reason_.empty());
}

}  // namespace hil::clock
