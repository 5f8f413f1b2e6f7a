// The node interface: "inputs stamped k -> core step -> outputs stamped k" (docs/lockstep.md, "The
// node interface"). Each stepping node (plant, actuator, controller) has exactly one per-step input
// topic; a StepInput owns its reader, the tick subscription, the checks on every sample and the
// schedule of the run (barrier, grant window, free-running producer, queue-ahead, free-running
// self), and calls the node's update(k, input) in step order. The node only constructs its
// writers, declares its input and its validity check, and implements update = core step + writes
// + ack.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "hil/framework/node.hpp"

namespace hil::common {

// How a node steps in this run, from the run configuration (step_mode).
enum class StepMode {
  // In the barrier, the input's producer too: step k on the input stamped k. The input's arrival
  // implies the grant (its producer computed step k only once granted), so no tick is read.
  kOnInput,
  // In the barrier, joining the grant: step k once a tick j >= k (TICK_STEP k grants every step up
  // to k, docs/lockstep.md "The grant window") and the input stamped k are both here, either order.
  kJoin,
  // kJoin with a producer that steps on ticks ahead of this node (the plant when the actuator is a
  // free-running rig): inputs of later steps are held, up to kStepQueueDepth steps ahead.
  kQueueAhead,
  // The producer is a free-running rig: on tick k, step k from the latest sample, whatever step
  // it names (it must be newer than the last one used), its age recorded and watched.
  kLatest,
  // This node is the free-running rig: period n of its own wall clock (NodeRuntime::
  // start_free_running) from the latest sample; no ticks, no acks.
  kOwnClock,
};
const char* to_string(StepMode mode);

// Steps of a kQueueAhead input held at most ahead of the step being computed.
inline constexpr std::uint64_t kStepQueueDepth = 64;

// The mode of `self` (a role name) reading the samples of `producer`: free-running self first,
// then a free-running producer; in the barrier, kOnInput unless the node joins the ticks, and
// kQueueAhead if the producer's own producer (names::producer_of) is a free-running rig, which
// makes the producer step on ticks, ahead of this node.
StepMode step_mode(const NodeRuntime& runtime, const std::string& self, const std::string& producer,
                   bool joins_ticks);

// What a node declares about its per-step input. Callbacks that run in a DDS listener thread run
// under the schedule's lock (one step at a time, in order), as each node's own lock did before:
// they must not call back into the StepInput except stop() and stopped().
template <class Sample>
struct StepInputSpec {
  const char* topic = nullptr;     // the node's one per-step input (topics::k*)
  const char* producer = nullptr;  // the role that writes it (names::k*)
  // In the barrier, step k also waits for the grant of step k (the controller, the first of the
  // chain). False: the input stamped k is itself the grant (kOnInput).
  bool joins_ticks = false;
  // The latest-sample watchdog (kLatest, kOwnClock; NodeRuntime::watch_latest_input).
  double max_age_periods = 5.0;
  double silence_s = 0.5;
  // "" if the sample's values can be used, else why not: rejected with that reason (logged with
  // the topic and the writer, counted). Checked after the writer's ownership and the stamp.
  std::function<std::string(const Sample&)> invalid;
  // The node's step k from `input`: core step, the step's writes stamped k, the ack. In the
  // barrier and kLatest it runs in a listener thread under the schedule's lock; in kOwnClock on the
  // rig's own thread, outside the lock (the copy of the input is taken under it): a listener
  // thread blocked on the lock must never be what a DDS write waits for.
  std::function<void(std::uint64_t k, const Sample& input)> update;

  // Optional, for what does not fit the schedule (each used by one node today):
  // A sample of the input topic that is not a step's input (the actuator's safe state, for the
  // plant): return true and the schedule ignores it. Runs in the listener thread, not under the
  // lock (it may call hold_latest).
  std::function<bool(const Sample&, const dds::SampleInfo&)> not_a_step;
  // The node's own use of the ticks (the plant: state 0 on tick 0, the tick arrival times): each
  // TICK_STEP of the run, under the lock, before the steps it grants. Never in kOwnClock.
  std::function<void(std::uint64_t tick)> on_tick;
  // Read every tick even if the schedule does not join them (the plant in real time measures the
  // state-to-delta latency from them); otherwise a kOnInput node sees only tick 0, the start.
  bool every_tick = false;
  // kLatest: the first step computed on ticks (the plant does step 0, state 0, in on_tick: it
  // needs no input).
  std::uint64_t first_latest_step = 0;
  // kOwnClock with the producer in the barrier: check its stamps as the barrier's (run id and
  // t_ns = step x dt, any step) instead of "newer than the last" (the plant rig's checks).
  bool own_clock_barrier_stamps = false;
  // kOwnClock: the rig's period instead of the default (nothing before the first sample, then
  // update(n, latest) with its age recorded); it reads the input with latest(). The plant rig
  // publishes its held state before any delta came.
  std::function<void(std::uint64_t n)> own_period;
};

template <class Sample, class PubSubType>
class StepInput {
 public:
  using Spec = StepInputSpec<Sample>;
  struct Latest {
    Sample sample;
    std::int64_t arrival_ns = 0;  // monotonic
  };

  StepInput(NodeRuntime& runtime, Spec spec)
      : rt_(runtime),
        spec_(std::move(spec)),
        mode_(step_mode(runtime, runtime.name(), spec_.producer, spec_.joins_ticks)),
        steps_(runtime.scenario().steps()),
        next_(mode_ == StepMode::kLatest ? spec_.first_latest_step : 0) {}
  StepInput(const StepInput&) = delete;
  StepInput& operator=(const StepInput&) = delete;

  // Creates the reader, subscribes to the ticks the schedule needs, arms the latest-sample
  // watchdog and starts the rig's own clock. Call once the node's writers exist, before READY.
  void start() {
    rt_.require_role(spec_.producer);
    reader_ = rt_.participant().template make_reader<Sample, PubSubType>(
        spec_.topic, rt_.data_qos(),
        [this](const Sample& sample, const dds::SampleInfo& info) { on_sample(sample, info); });
    const bool joins = joins_ticks();
    if (mode_ != StepMode::kOwnClock && (joins || spec_.on_tick)) {
      rt_.subscribe_ticks([this](const hil::ClockTick& tick) { on_tick(tick.stamp().step()); },
                          joins || spec_.every_tick);
    }
    if (latest_sample()) {
      rt_.watch_latest_input(spec_.topic, spec_.producer, spec_.max_age_periods, spec_.silence_s);
    }
    if (mode_ == StepMode::kOwnClock) {
      rt_.start_free_running([this](std::uint64_t n) { own_period(n); });
    }
  }

  StepMode mode() const { return mode_; }
  // The input is a free-running rig's latest sample, or this node is the rig.
  bool latest_sample() const { return mode_ == StepMode::kLatest || mode_ == StepMode::kOwnClock; }
  // Writers matched on the input topic (the node's peer check).
  std::size_t matched_writers() const { return reader_.matched_count(); }

  // The latest accepted sample and its arrival (kLatest, kOwnClock), if any: a copy, taken under
  // the lock, for a rig's own period.
  std::optional<Latest> latest() const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_) return std::nullopt;
    return Latest{latest_, arrival_ns_};
  }
  // Replaces the value of the latest sample without counting an arrival (its stamp order and age
  // stay): the plant rig holds the actuator's safe command.
  void hold_latest(const Sample& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = sample;
  }
  // No step runs any more (the plant diverged and failed the run). Callable from update.
  void stop() { stopped_.store(true); }
  bool stopped() const { return stopped_.load(); }
  // Runs f(next step) with no step running meanwhile (under the lock): the actuator's safe state.
  template <class F>
  void exclusive(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f(next_);
  }

 private:
  bool joins_ticks() const {
    return mode_ == StepMode::kJoin || mode_ == StepMode::kQueueAhead || mode_ == StepMode::kLatest;
  }

  std::optional<std::uint64_t> last_step() const {
    return have_ ? std::optional<std::uint64_t>(last_step_) : std::nullopt;
  }

  // The stamp checks of the mode (NodeRuntime::accept_stamp / accept_rig_stamp log and count).
  bool accept_stamp(const Sample& sample, const dds::SampleInfo& info) {
    switch (mode_) {
      case StepMode::kOnInput:
      case StepMode::kJoin:
        return rt_.accept_stamp(sample.stamp(), spec_.topic, info, next_);
      case StepMode::kQueueAhead: {
        if (!rt_.accept_stamp(sample.stamp(), spec_.topic, info, std::nullopt)) return false;
        const std::uint64_t step = sample.stamp().step();
        if (step < next_ || step >= next_ + kStepQueueDepth || queued_.count(step) != 0u) {
          rt_.reject(spec_.topic, info, RejectReason::kStep, [&] {
            return "step " + std::to_string(step) + " outside [" + std::to_string(next_) + ", " +
                   std::to_string(next_ + kStepQueueDepth) + ") or repeated";
          });
          return false;
        }
        return true;
      }
      case StepMode::kLatest:
        // The latest sample counts, whichever step it names (a rig stamps its own).
        return rt_.accept_rig_stamp(sample.stamp(), spec_.topic, info, last_step());
      case StepMode::kOwnClock:
        if (spec_.own_clock_barrier_stamps && !rt_.free_running(spec_.producer)) {
          return rt_.accept_stamp(sample.stamp(), spec_.topic, info, std::nullopt);
        }
        return rt_.accept_rig_stamp(sample.stamp(), spec_.topic, info, last_step());
    }
    return false;
  }

  void on_sample(const Sample& sample, const dds::SampleInfo& info) {
    // The writer first: a foreign participant's sample is never used, not even as the safe state.
    if (!rt_.accept_writer(spec_.topic, info)) return;
    if (spec_.not_a_step && spec_.not_a_step(sample, info)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!accept_stamp(sample, info)) return;
    if (spec_.invalid) {
      if (const std::string why = spec_.invalid(sample); !why.empty()) {
        rt_.reject(spec_.topic, info, RejectReason::kValue, why);
        return;
      }
    }
    switch (mode_) {
      case StepMode::kOnInput:
        if (!stopped_.load()) {
          const std::uint64_t k = next_++;
          spec_.update(k, sample);
        }
        return;
      case StepMode::kJoin:
        held_ = sample;
        have_ = true;
        break;
      case StepMode::kQueueAhead:
        queued_[sample.stamp().step()] = sample;
        break;
      case StepMode::kLatest:
      case StepMode::kOwnClock:
        latest_ = sample;
        last_step_ = sample.stamp().step();
        arrival_ns_ = monotonic_ns();
        rt_.latest_input_arrived(arrival_ns_);
        have_ = true;
        if (mode_ == StepMode::kOwnClock) return;  // the rig's own clock steps it
        break;
    }
    run_ready();
  }

  void on_tick(std::uint64_t tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (spec_.on_tick) spec_.on_tick(tick);
    if (!joins_ticks()) return;
    if (!have_tick_ || tick > tick_) tick_ = tick;
    have_tick_ = true;
    run_ready();
  }

  // Every step the schedule allows now, in order (under the lock). Idempotent: every change that
  // can allow a step (a tick, an input) calls it.
  void run_ready() {
    switch (mode_) {
      case StepMode::kJoin:
        if (!stopped_.load() && have_ && have_tick_ && tick_ >= next_) {
          have_ = false;
          const std::uint64_t k = next_++;
          spec_.update(k, held_);
        }
        return;
      case StepMode::kQueueAhead:
        while (!stopped_.load() && have_tick_ && tick_ >= next_ && !queued_.empty() &&
               queued_.begin()->first == next_) {
          held_ = queued_.begin()->second;
          queued_.erase(queued_.begin());
          const std::uint64_t k = next_++;
          spec_.update(k, held_);
        }
        return;
      case StepMode::kLatest:
        // Behind the ticks (an overrun, or no sample yet): each missed step still runs, in order.
        while (!stopped_.load() && have_ && have_tick_ && tick_ >= next_ && next_ < steps_) {
          rt_.latest_input_used(arrival_ns_, monotonic_ns());
          const std::uint64_t k = next_++;
          spec_.update(k, latest_);
        }
        return;
      case StepMode::kOnInput:
      case StepMode::kOwnClock:
        return;
    }
  }

  // A rig's period n: the copy of the input under the lock, the step outside it.
  void own_period(std::uint64_t n) {
    if (spec_.own_period) {
      spec_.own_period(n);
      return;
    }
    if (stopped_.load()) return;
    const auto input = latest();
    if (!input) return;  // nothing received yet: nothing to compute from
    rt_.latest_input_used(input->arrival_ns, monotonic_ns());
    spec_.update(n, input->sample);
  }

  NodeRuntime& rt_;
  const Spec spec_;
  const StepMode mode_;
  const std::uint64_t steps_;
  dds::Reader<Sample, PubSubType> reader_;
  std::atomic<bool> stopped_{false};

  mutable std::mutex mutex_;
  std::uint64_t next_;  // the next step to compute
  std::uint64_t tick_ = 0;
  bool have_tick_ = false;
  bool have_ = false;  // held_ (kJoin) or latest_ (kLatest, kOwnClock) holds a sample
  Sample held_;        // kJoin: the input of step next_; kQueueAhead: the one being used
  std::map<std::uint64_t, Sample> queued_;  // kQueueAhead
  Sample latest_;                           // kLatest, kOwnClock
  std::uint64_t last_step_ = 0;
  std::int64_t arrival_ns_ = 0;
};

}  // namespace hil::common
