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

#include "hil/common/protocol/step_schedule.hpp"
#include "hil/framework/node.hpp"

namespace hil::common {

// The schedule's modes and rules are the DDS-free protocol's
// (hil/common/protocol/step_schedule.hpp).
using protocol::kStepQueueDepth;
using protocol::StepMode;
using protocol::to_string;

// The mode of `self` (a role name) reading the samples of `producer` in the runtime's run
// (protocol::step_mode with the run configuration's free-running rigs).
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
  using Latest = typename protocol::StepSchedule<Sample>::Latest;

  StepInput(NodeRuntime& runtime, Spec spec)
      : rt_(runtime),
        spec_(std::move(spec)),
        schedule_(settings(runtime, spec_)),
        mode_(schedule_.mode()) {}
  StepInput(const StepInput&) = delete;
  StepInput& operator=(const StepInput&) = delete;

  // Creates the reader, subscribes to the ticks the schedule needs, arms the latest-sample
  // watchdog and starts the rig's own clock. Call once the node's writers exist, before READY.
  void start() {
    rt_.require_role(spec_.producer);
    reader_ = rt_.participant().template make_reader<Sample, PubSubType>(
        spec_.topic, rt_.data_qos(),
        [this](const Sample& sample, const dds::SampleInfo& info) { on_sample(sample, info); });
    const bool joins = protocol::joins_ticks(mode_);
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
  bool latest_sample() const { return protocol::latest_sample(mode_); }
  // Writers matched on the input topic (the node's peer check).
  std::size_t matched_writers() const { return reader_.matched_count(); }

  // The latest accepted sample and its arrival (kLatest, kOwnClock), if any: a copy, taken under
  // the lock, for a rig's own period.
  std::optional<Latest> latest() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return schedule_.latest();
  }
  // Replaces the value of the latest sample without counting an arrival (its stamp order and age
  // stay): the plant rig holds the actuator's safe command.
  void hold_latest(const Sample& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    schedule_.hold_latest(sample);
  }
  // No step runs any more (the plant diverged and failed the run). Callable from update.
  void stop() { schedule_.stop(); }
  bool stopped() const { return schedule_.stopped(); }
  // Runs f(next step) with no step running meanwhile (under the lock): the actuator's safe state.
  template <class F>
  void exclusive(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f(schedule_.next());
  }

 private:
  static protocol::ScheduleSettings settings(const NodeRuntime& runtime, const Spec& spec) {
    protocol::ScheduleSettings s;
    s.mode = step_mode(runtime, runtime.name(), spec.producer, spec.joins_ticks);
    s.run_id = runtime.run_id();
    s.dt_ns = runtime.run_config().dt_ns();
    s.steps = runtime.scenario().steps();
    s.first_latest_step = spec.first_latest_step;
    s.producer_stamps_barrier =
        spec.own_clock_barrier_stamps && !runtime.free_running(spec.producer);
    return s;
  }

  void on_sample(const Sample& sample, const dds::SampleInfo& info) {
    // The writer first: a foreign participant's sample is never used, not even as the safe state.
    if (!rt_.accept_writer(spec_.topic, info)) return;
    if (spec_.not_a_step && spec_.not_a_step(sample, info)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const protocol::Stamp stamp{sample.stamp().run_id(), sample.stamp().step(),
                                sample.stamp().t_ns()};
    if (!rt_.judge_stamp(schedule_.check(stamp), spec_.topic, info)) return;
    if (spec_.invalid) {
      if (const std::string why = spec_.invalid(sample); !why.empty()) {
        rt_.reject(spec_.topic, info, RejectReason::kValue, why);
        return;
      }
    }
    std::int64_t arrival_ns = 0;
    if (latest_sample()) {
      arrival_ns = monotonic_ns();
      rt_.latest_input_arrived(arrival_ns);
    }
    schedule_.accept(sample, stamp.step, arrival_ns);
    run_ready();
  }

  void on_tick(std::uint64_t tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (spec_.on_tick) spec_.on_tick(tick);
    if (!protocol::joins_ticks(mode_)) return;
    schedule_.tick(tick);
    run_ready();
  }

  // Every step the schedule allows now, in order (under the lock). A latest sample's age is
  // recorded and judged as it is used.
  void run_ready() {
    schedule_.run_ready([this](std::uint64_t k, const Sample& input, std::int64_t arrival_ns) {
      if (mode_ == StepMode::kLatest) rt_.latest_input_used(arrival_ns, monotonic_ns());
      spec_.update(k, input);
    });
  }

  // A rig's period n: the copy of the input under the lock, the step outside it.
  void own_period(std::uint64_t n) {
    if (spec_.own_period) {
      spec_.own_period(n);
      return;
    }
    if (stopped()) return;
    const auto input = latest();
    if (!input) return;  // nothing received yet: nothing to compute from
    rt_.latest_input_used(input->arrival_ns, monotonic_ns());
    spec_.update(n, input->sample);
  }

  NodeRuntime& rt_;
  const Spec spec_;
  protocol::StepSchedule<Sample> schedule_;  // under mutex_
  const StepMode mode_;
  dds::Reader<Sample, PubSubType> reader_;
  mutable std::mutex mutex_;
};

}  // namespace hil::common
