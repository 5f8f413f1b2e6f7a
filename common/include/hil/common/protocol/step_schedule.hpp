// When step k of a participant runs, and on which input (docs/lockstep.md, "The node interface"),
// without DDS: the schedule of the one per-step input of a stepping participant, driven by events
// (a sample accepted, a tick of the run) and handing out the steps that may run, in order. The Fast
// DDS binding (StepInput in hil/framework/step_input.hpp) and the Cyclone plant drive the same
// schedule; the unit tests drive it in virtual time (tests/common/protocol_test.cpp).
//
// Not thread-safe: the caller serialises every call (the bindings hold one lock per input), except
// stop() and stopped(), which any thread may call.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "hil/common/protocol/stamp.hpp"

namespace hil::common::protocol {

// How a participant steps in this run, from the run configuration.
enum class StepMode {
  // In the barrier, the input's producer too: step k on the input stamped k. The input's arrival
  // implies the grant (its producer computed step k only once granted), so no tick is read.
  kOnInput,
  // In the barrier, joining the grant: step k once a tick j >= k (TICK_STEP k grants every step up
  // to k, docs/lockstep.md "The grant window") and the input stamped k are both here, either order.
  kJoin,
  // kJoin with a producer that steps on ticks ahead of this participant (the controller when the
  // actuator is a free-running rig): inputs of later steps are held, up to kStepQueueDepth ahead.
  kQueueAhead,
  // The producer is a free-running rig: on tick k, step k from the latest sample, whatever step
  // it names (it must be newer than the last one used), its age recorded and watched.
  kLatest,
  // This participant is the free-running rig: period n of its own wall clock from the latest
  // sample; no ticks, no acks.
  kOwnClock,
};
const char* to_string(StepMode mode);

// Steps of a kQueueAhead input held at most ahead of the step being computed.
inline constexpr std::uint64_t kStepQueueDepth = 64;

// The mode of `self` (a role) reading the samples of `producer`: free-running self first, then a
// free-running producer; in the barrier, kOnInput unless the participant joins the ticks, and
// kQueueAhead if the producer's own producer (names::producer_of) is a free-running rig, which
// makes the producer step on ticks, ahead of this participant. `free_running(name)`: whether the
// run's configuration lists `name` as a free-running rig.
StepMode step_mode(const std::function<bool(const std::string&)>& free_running,
                   const std::string& self, const std::string& producer, bool joins_ticks);

// Whether the schedule of `mode` reads every tick (the steps wait for the grant).
inline bool joins_ticks(StepMode mode) {
  return mode == StepMode::kJoin || mode == StepMode::kQueueAhead || mode == StepMode::kLatest;
}
// Whether the input is a free-running rig's latest sample, or this participant is the rig.
inline bool latest_sample(StepMode mode) {
  return mode == StepMode::kLatest || mode == StepMode::kOwnClock;
}

// What a schedule is set up with, from the run configuration.
struct ScheduleSettings {
  StepMode mode = StepMode::kOnInput;
  std::uint64_t run_id = 0;
  std::int64_t dt_ns = 0;
  std::uint64_t steps = 0;  // the run's number of steps
  // kLatest: the first step computed on ticks (the plant computes nothing on tick 0: state 0
  // needs no input).
  std::uint64_t first_latest_step = 0;
  // kOwnClock with the producer in the barrier: its stamps are the barrier's (run id and t_ns =
  // step x dt, any step), not "newer than the last" (the plant rig next to the barrier's actuator).
  bool producer_stamps_barrier = false;
};

template <class Sample>
class StepSchedule {
 public:
  struct Latest {
    Sample sample;
    std::int64_t arrival_ns = 0;  // monotonic
  };

  explicit StepSchedule(const ScheduleSettings& settings)
      : settings_(settings),
        next_(settings.mode == StepMode::kLatest ? settings.first_latest_step : 0) {}

  StepMode mode() const { return settings_.mode; }
  // The next step to compute (the stamp a barrier input must carry).
  std::uint64_t next() const { return next_; }

  // Event: a sample of the input from the run's producer arrived (the writer's ownership is the
  // caller's check, first). The stamp's check for this mode; a sample is used only if it passes
  // and its values are valid (the caller's check), then accept() takes it.
  StampVerdict check(const Stamp& stamp) const {
    switch (settings_.mode) {
      case StepMode::kOnInput:
      case StepMode::kJoin:
        return check_barrier_stamp(stamp, settings_.run_id, settings_.dt_ns, next_);
      case StepMode::kQueueAhead: {
        const StampVerdict barrier =
            check_barrier_stamp(stamp, settings_.run_id, settings_.dt_ns, std::nullopt);
        if (!barrier.ok()) return barrier;
        if (stamp.step < next_ || stamp.step >= next_ + kStepQueueDepth ||
            queued_.count(stamp.step) != 0u) {
          return StampVerdict::outside_queue(stamp.step, next_, next_ + kStepQueueDepth);
        }
        return barrier;
      }
      case StepMode::kLatest:
        return check_rig_stamp(stamp, settings_.run_id, last_step());
      case StepMode::kOwnClock:
        if (settings_.producer_stamps_barrier) {
          return check_barrier_stamp(stamp, settings_.run_id, settings_.dt_ns, std::nullopt);
        }
        return check_rig_stamp(stamp, settings_.run_id, last_step());
    }
    return StampVerdict::other_run(stamp.run_id, settings_.run_id);
  }

  // Event: a checked sample of step `step`, arrived at `arrival_ns` (monotonic): held (on input,
  // join), queued (queue ahead) or kept as the latest (latest, own clock).
  void accept(const Sample& sample, std::uint64_t step, std::int64_t arrival_ns) {
    switch (settings_.mode) {
      case StepMode::kOnInput:
      case StepMode::kJoin:
        held_ = sample;
        have_ = true;
        return;
      case StepMode::kQueueAhead:
        queued_[step] = sample;
        return;
      case StepMode::kLatest:
      case StepMode::kOwnClock:
        latest_ = sample;
        last_step_ = step;
        arrival_ns_ = arrival_ns;
        have_ = true;
        return;
    }
  }

  // Event: TICK_STEP k of the run (the grant of every step up to k). Ticks never go back.
  void tick(std::uint64_t k) {
    if (!have_tick_ || k > tick_) tick_ = k;
    have_tick_ = true;
  }

  // Runs every step the schedule allows now, in order: run(k, input, arrival_ns), arrival_ns
  // being the latest sample's in kLatest (its age is the caller's to record) and 0 otherwise.
  // Idempotent: call it after every event that can allow a step. Returns the steps run. Never a
  // step in kOwnClock (the rig's own clock steps it, from latest()).
  template <class Run>
  std::size_t run_ready(Run&& run) {
    std::size_t ran = 0;
    switch (settings_.mode) {
      case StepMode::kOnInput:
        if (!stopped() && have_) {
          have_ = false;
          run(next_++, static_cast<const Sample&>(held_), std::int64_t{0});
          ++ran;
        }
        break;
      case StepMode::kJoin:
        if (!stopped() && have_ && have_tick_ && tick_ >= next_) {
          have_ = false;
          run(next_++, static_cast<const Sample&>(held_), std::int64_t{0});
          ++ran;
        }
        break;
      case StepMode::kQueueAhead:
        while (!stopped() && have_tick_ && tick_ >= next_ && !queued_.empty() &&
               queued_.begin()->first == next_) {
          held_ = queued_.begin()->second;
          queued_.erase(queued_.begin());
          run(next_++, static_cast<const Sample&>(held_), std::int64_t{0});
          ++ran;
        }
        break;
      case StepMode::kLatest:
        // Behind the ticks (an overrun, or no sample yet): each missed step still runs, in order.
        while (!stopped() && have_ && have_tick_ && tick_ >= next_ && next_ < settings_.steps) {
          run(next_++, static_cast<const Sample&>(latest_), arrival_ns_);
          ++ran;
        }
        break;
      case StepMode::kOwnClock:
        break;
    }
    return ran;
  }

  // The latest accepted sample and its arrival (kLatest, kOwnClock), if any: a copy.
  std::optional<Latest> latest() const {
    if (!have_ || !latest_sample(settings_.mode)) return std::nullopt;
    return Latest{latest_, arrival_ns_};
  }
  // Replaces the value of the latest sample without counting an arrival (its stamp order and age
  // stay): a plant rig holds the actuator's safe command.
  void hold_latest(const Sample& sample) { latest_ = sample; }

  // No step runs any more (the participant failed the run). Any thread.
  void stop() { stopped_.store(true); }
  bool stopped() const { return stopped_.load(); }

 private:
  std::optional<std::uint64_t> last_step() const {
    return have_ ? std::optional<std::uint64_t>(last_step_) : std::nullopt;
  }

  const ScheduleSettings settings_;
  std::atomic<bool> stopped_{false};
  std::uint64_t next_;
  std::uint64_t tick_ = 0;
  bool have_tick_ = false;
  bool have_ = false;  // held_ (on input, join) or latest_ (latest, own clock) holds a sample
  Sample held_{};      // on input, join: the input of step next_; queue ahead: the one being used
  std::map<std::uint64_t, Sample> queued_;  // queue ahead
  Sample latest_{};                         // latest, own clock
  std::uint64_t last_step_ = 0;
  std::int64_t arrival_ns_ = 0;
};

}  // namespace hil::common::protocol
