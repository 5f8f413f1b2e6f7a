// The clock master's real time (clock_core.hpp, docs/realtime.md): the ticker, tick k at t0 + k dt,
// and who overran when a step is not finished by its deadline; the overrun counters and the tick
// jitter.
#include <algorithm>
#include <limits>

#include "hil/clock/clock_core.hpp"
#include "hil/common/names.hpp"

namespace hil::clock {

// A run of consecutive overruns of slot `slot` ends at tick `step`: a long one (a stall, not a
// scheduling hiccup) is logged with the ticks it covered.
void ClockCore::end_streak_locked(std::size_t slot, std::uint64_t step) {
  if (overrun_streak_[slot] >= 10) {
    log_->warn("overrun streak: {} held the chain for {} consecutive ticks ({}..{})",
               slot_name(slot), overrun_streak_[slot], streak_start_[slot], step - 1);
  }
  overrun_streak_[slot] = 0;
}

// The name an overrun slot is charged to: a participant, or the clock (the last slot).
const std::string& ClockCore::slot_name(std::size_t slot) const {
  static const std::string clock_name = common::names::kClock;
  return slot < settings_.required.size() ? settings_.required[slot] : clock_name;
}

// The slots reported: every participant's, and the clock's only if it overran. With
// timing_mutex_ held.
std::size_t ClockCore::reported_slots_locked() const {
  return settings_.required.size() + (overruns_.back() > 0 ? 1 : 0);
}

// Who holds the earliest unfinished part of the steps now (ties: the earliest in the chain).
std::size_t ClockCore::blocking_participant_locked() const {
  std::size_t best = chain_.front();
  for (const std::size_t who : chain_) {
    if (last_acked_[who] < last_acked_[best]) best = who;
  }
  return best;
}

// The last step participant `who` had finished by `deadline_ns` (-1: none), from the arrival
// times of its acknowledgements. Steps older than the history count as finished in time.
std::int64_t ClockCore::finished_by_locked(std::size_t who, std::int64_t deadline_ns) const {
  const std::int64_t last = last_acked_[who];
  const std::int64_t oldest = std::max<std::int64_t>(-1, last - kHistorySteps);
  for (std::int64_t s = last; s > oldest; --s) {
    const AckArrival& a = ack_arrivals_[who][static_cast<std::size_t>(s) % kAckHistory];
    if (a.step == s && a.arrived_ns <= deadline_ns) return s;
  }
  return oldest;
}

// Tick `step` is due at `deadline_ns`: step - 1 must have been finished by then, else the
// participant holding the earliest unfinished part of the steps at the deadline overran (ties: the
// earliest in the causal chain); or the clock did, if it published that step's tick less than half
// a period before this deadline (the chain had no time to finish it). Judged by when the
// acknowledgements arrived, not by what has arrived when the ticker gets here: the ticker itself
// can be late (descheduled on a loaded machine, or blocked in a write to a stalled peer's port),
// and a check made late would charge whoever happens to lag in the catch-up. With step_mutex_
// held. Returns false if a hard overrun aborts the run.
bool ClockCore::check_overrun_locked(std::uint64_t step, std::int64_t deadline_ns) {
  // Step 0 is not judged: its chain opens every writer's first delivery, which can take
  // milliseconds once per run.
  std::size_t who = chain_.front();
  std::int64_t held = std::numeric_limits<std::int64_t>::max();
  if (step > 1) {
    for (const std::size_t i : chain_) {
      const std::int64_t finished = finished_by_locked(i, deadline_ns);
      if (finished < held) {
        held = finished;
        who = i;
      }
    }
  }
  if (step <= 1 || held >= static_cast<std::int64_t>(step) - 1) {
    for (std::size_t i = 0; i < overrun_streak_.size(); ++i) end_streak_locked(i, step);
    return true;
  }
  const std::int64_t unfinished = held + 1;
  const TickRecord& tick = tick_records_[static_cast<std::size_t>(unfinished) % kAckHistory];
  // The clock's own overrun if that step's tick left it less than half a period before this
  // deadline (a tick published late, or the catch-up after the ticker was held up). Only the first
  // deadline or two after a late tick: a step still unfinished a period after its tick is its
  // participant's.
  if (tick.step == unfinished && deadline_ns - tick.published_ns < settings_.dt_ns / 2) {
    who = settings_.required.size();
  }
  const std::string& name = slot_name(who);
  {
    std::lock_guard<std::mutex> lock(timing_mutex_);
    ++overruns_[who];
    ++total_overruns_;
  }
  // Consecutive ticks at which `who` held the chain (hard:N counts them).
  for (std::size_t i = 0; i < overrun_streak_.size(); ++i) {
    if (i != who) {
      end_streak_locked(i, step);
    } else if (overrun_streak_[i]++ == 0) {
      streak_start_[i] = step;
    }
  }
  if (const long after = hard_after(name);
      after > 0 && overrun_streak_[who] >= static_cast<std::uint64_t>(after)) {
    abort_reason_ = name + " overran step " + std::to_string(step - 1) + " (overrun policy hard" +
                    (after > 1 ? ":" + std::to_string(after) + ", " + std::to_string(after) +
                                     " consecutive overruns"
                               : std::string()) +
                    "): not finished when tick " + std::to_string(step) + " was due (" +
                    std::to_string(settings_.dt_ns / 1000) + " us per step)";
    return false;
  }
  if (total_overruns_ <= 10 || (total_overruns_ & (total_overruns_ - 1)) == 0) {
    log_->warn("overrun: {} had not finished step {} when tick {} was due ({} overruns so far)",
               name, step - 1, step, total_overruns_);
  }
  return true;
}

// Real time: tick k at t0 + k dt (absolute deadlines: no drift), whether or not step k - 1 is
// finished (if not, an overrun). Paused time shifts t0.
void ClockCore::run_ticker() {
  std::int64_t t0 = env_.now_ns() + 1'000'000;  // 1 ms for the first deadline to be in time
  auto due = [&](std::uint64_t k) { return t0 + static_cast<std::int64_t>(k) * settings_.dt_ns; };
  for (std::uint64_t k = 0; k <= settings_.steps && !stop_ticker_.load(); ++k) {
    env_.sleep_until_ns(due(k));
    std::unique_lock<std::mutex> lock(step_mutex_);
    if (stop_ticker_.load() || !abort_reason_.empty()) return;
    if (paused_) {
      // Wait for the resume here (the supervisor publishes PAUSE/RESUME); then shift t0 by the
      // pause, so the deadlines stay dt apart in running time.
      const std::int64_t paused_at = env_.now_ns();
      while (paused_ && !stop_ticker_.load() && abort_reason_.empty()) {
        lock.unlock();
        env_.sleep_for_ns(1'000'000);
        lock.lock();
      }
      t0 += env_.now_ns() - paused_at;
      if (stop_ticker_.load() || !abort_reason_.empty()) return;
    }
    if (!check_overrun_locked(k, due(k))) return;
    if (k == settings_.steps) return;  // the last step's deadline: checked, nothing more to tick
    const std::int64_t published_ns = env_.now_ns();
    tick_jitter_.add(published_ns - due(k));
    tick_records_[k % kAckHistory] = {static_cast<std::int64_t>(k), published_ns};
    publish_tick_locked(TickKind::kStep, k);
  }
}

ClockTiming ClockCore::timing() const {
  ClockTiming out;
  out.tick_jitter = tick_jitter_.stats();
  std::lock_guard<std::mutex> lock(timing_mutex_);
  out.total_overruns = total_overruns_;
  for (std::size_t i = 0; i < reported_slots_locked(); ++i)
    out.overruns.emplace_back(slot_name(i), overruns_[i]);
  return out;
}

std::string ClockCore::describe_overruns() const {
  std::string out;
  for (const auto& [name, count] : timing().overruns)
    out += (out.empty() ? "" : ", ") + name + " " + std::to_string(count);
  return out;
}

}  // namespace hil::clock
