// The Fast DDS host of a participant (hil/framework/participant.hpp): the one place where a
// participant's step meets the protocol. It owns the input (StepInput: reader, ticks, checks,
// schedule), one writer per output type, the stamps, the acks, the peer check, the mock-rig faults
// of a free-running participant and the safe state; run_participant_main() is a participant's
// whole main().
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include "hil/common/step.hpp"
#include "hil/framework/contract.hpp"
#include "hil/framework/mock_rig.hpp"
#include "hil/framework/node.hpp"
#include "hil/framework/participant.hpp"
#include "hil/framework/step_input.hpp"

namespace hil::common {

// The watchdog limits of the input on `topic` (scenario [watchdog]).
double input_max_age_periods(const Scenario& scenario, const char* topic);

// "" when the writers of a participant's outputs have their readers, else what is missing. For an
// output topic: its consumer, and the recorder if the topic is recorded and the recorder is in the
// barrier; reliable readers only: a best-effort observer (hil-monitor) matching first must not make
// a participant READY before a consumer of the run is matched (it would lose step 0).
std::string missing_readers(const char* topic, const char* consumer, bool recorded,
                            bool recorder_in_run, std::size_t reliable_readers);

template <class P>
class ParticipantHost {
 public:
  using In = typename P::Input;
  using Outputs = typename P::Outputs;
  using InTopic = contract::Topic<In>;
  static constexpr std::size_t kOutputs = std::tuple_size_v<Outputs>;
  static constexpr const char* role() {
    return contract::Topic<std::tuple_element_t<0, Outputs>>::writer;
  }

  ParticipantHost(NodeRuntime& runtime, std::unique_ptr<P> participant, const Scenario& scenario,
                  const MockRig& mock)
      : rt_(runtime),
        p_(std::move(participant)),
        dt_ns_(scenario.dt_ns()),
        steps_(scenario.steps()),
        realtime_(runtime.realtime()),
        mock_(mock),
        input_(runtime, input_spec(scenario)),
        rig_(input_.mode() == StepMode::kOwnClock) {
    make_writers(std::make_index_sequence<kOutputs>{});
    if constexpr (!P::kStateful) input_.start();
    bool recorder = false;
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) recorder = true;
    }
    rt_.set_peer_check([this, recorder] { return missing(recorder); });
    if constexpr (P::kStateful) {
      // The input starts last: a free-running participant's period reads what is set above.
      input_.start();
      if (rig_ && !rt_.free_running(InTopic::writer) && InTopic::has_safe_state) {
        // A rig next to the producer of the barrier: both see TICK_STOP, and the producer sends
        // its safe state only then. Ending at once would race it (a loaded machine let the rig exit
        // 12 ms before the sample was sent): wait a bounded second for it.
        rt_.set_end_hook([this] {
          std::unique_lock<std::mutex> lock(safe_mutex_);
          if (!safe_cv_.wait_for(lock, std::chrono::seconds(1), [this] { return safe_received_; }))
            rt_.log().warn("no safe state from the {} within 1 s of the end", InTopic::writer);
        });
      }
    } else if constexpr (contract::Topic<typename P::SafeSample>::has_safe_state) {
      rt_.set_end_hook([this] { go_safe(); });
    }
  }
  ParticipantHost(const ParticipantHost&) = delete;
  ParticipantHost& operator=(const ParticipantHost&) = delete;

 private:
  template <class T>
  using WriterOf = dds::Writer<T, typename contract::Topic<T>::PubSub>;
  template <class Tuple>
  struct WritersOf;
  template <class... T>
  struct WritersOf<std::tuple<T...>> {
    using type = std::tuple<WriterOf<T>...>;
  };

  template <std::size_t... I>
  void make_writers(std::index_sequence<I...>) {
    ((std::get<I>(writers_) =
          rt_.participant()
              .template make_writer<
                  std::tuple_element_t<I, Outputs>,
                  typename contract::Topic<std::tuple_element_t<I, Outputs>>::PubSub>(
                  contract::Topic<std::tuple_element_t<I, Outputs>>::name, rt_.data_qos())),
     ...);
  }

  std::string missing(bool recorder) const {
    std::string missing;
    add_missing_readers(missing, recorder, std::make_index_sequence<kOutputs>{});
    if (input_.matched_writers() < 1) {
      missing += (missing.empty() ? "" : ", ") + std::string(InTopic::writer) + " writing " +
                 InTopic::name;
    }
    return missing;
  }
  template <std::size_t... I>
  void add_missing_readers(std::string& missing, bool recorder, std::index_sequence<I...>) const {
    auto add = [&missing](const std::string& what) {
      if (!what.empty()) missing += (missing.empty() ? "" : ", ") + what;
    };
    (add(readers_missing<I>(recorder)), ...);
  }
  template <std::size_t I>
  std::string readers_missing(bool recorder) const {
    using Topic = contract::Topic<std::tuple_element_t<I, Outputs>>;
    return missing_readers(Topic::name, Topic::consumer, Topic::recorded, recorder,
                           std::get<I>(writers_).matched_reliable_count());
  }

  StepInputSpec<In> input_spec(const Scenario& scenario) {
    StepInputSpec<In> spec;
    spec.topic = InTopic::name;
    spec.producer = InTopic::writer;
    // The consumer of the plant's state is the first of the step's chain: it joins the grant.
    spec.joins_ticks = std::is_same_v<In, hil::PlantState>;
    spec.max_age_periods = input_max_age_periods(scenario, InTopic::name);
    spec.silence_s = scenario.watchdog.rig_silence_s;
    spec.invalid = [this](const In& input) { return p_->invalid(input); };
    if constexpr (InTopic::has_safe_state) {
      spec.not_a_step = [this](const In& input, const dds::SampleInfo&) {
        return safe_state_arrived(input);
      };
    }
    if constexpr (P::kStateful) {
      spec.update = [this](std::uint64_t k, const In& input) { stateful_step(k, input); };
      spec.on_tick = [this](std::uint64_t k) { on_tick(k); };
      spec.every_tick = realtime_;  // the loop latency is measured from every tick
      spec.first_latest_step = 1;   // y_0 goes out on tick 0, before any input
      spec.own_clock_barrier_stamps = true;
      spec.own_period = [this](std::uint64_t n) { stateful_period(n); };
    } else {
      spec.update = [this](std::uint64_t k, const In& input) { feedthrough_step(k, input); };
      spec.own_period = [this](std::uint64_t n) { feedthrough_period(n); };
    }
    return spec;
  }

  // Stamps every output k (and the framework's compute_ns) and writes them in declaration order.
  void publish(Outputs& outputs, std::uint64_t k, std::int64_t compute_ns) {
    std::apply(
        [&](auto&... sample) {
          ((contract::stamp(sample, rt_.run_id(), k, dt_ns_),
            contract::Topic<std::decay_t<decltype(sample)>>::set_compute_ns(sample, compute_ns)),
           ...);
        },
        outputs);
    write_all(outputs, std::make_index_sequence<kOutputs>{});
  }
  template <std::size_t... I>
  void write_all(const Outputs& outputs, std::index_sequence<I...>) {
    (std::get<I>(writers_).write(std::get<I>(outputs)), ...);
  }

  // A step failed (StepFailed, or anything a participant's code threw): no step runs any more and
  // the run fails with the message. Never lets an exception out of a listener thread.
  template <class F>
  bool guarded(F&& f) noexcept {
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      fail_step(e.what());
    } catch (...) {
      fail_step("a step failed with an unknown exception");
    }
    return false;
  }
  void fail_step(const char* what) noexcept {
    input_.stop();
    try {
      rt_.fail(what);
    } catch (...) {
    }
  }

  // --- y_k = g(k, u_k)
  void feedthrough_step(std::uint64_t k, const In& input, std::int64_t period_start_ns = 0) {
    const std::int64_t start = monotonic_ns();
    std::lock_guard<std::mutex> lock(step_mutex_);
    Outputs outputs;
    if (!guarded([&] { outputs = p_->step(k, input); })) return;
    const std::int64_t compute_ns = monotonic_ns() - start;
    last_step_ = k;
    if (!rig_) {
      publish(outputs, k, compute_ns);
      rt_.ack(k, compute_ns);
    } else if (mock_filter(k)) {
      mock_.delay(period_start_ns);
      publish(outputs, k, compute_ns);
    }
  }
  // Period n of a free-running feedthrough participant: from the latest input, if any yet.
  void feedthrough_period(std::uint64_t n) {
    const std::int64_t period_start_ns = monotonic_ns();
    mock_die(n);
    if (input_.stopped()) return;
    const auto input = input_.latest();
    if (!input) return;  // nothing received yet: nothing to compute from
    rt_.latest_input_used(input->arrival_ns, monotonic_ns());
    feedthrough_step(n, input->sample, period_start_ns);
  }

  // --- y_k = h(x_k), x_{k+1} = f(k, x_k, u_k)
  void publish_state(std::uint64_t k) {
    Outputs outputs{p_->output(k)};
    publish(outputs, k, 0);
  }
  // Each tick of the run (not as a rig), under the schedule's lock.
  void on_tick(std::uint64_t k) {
    if (k == 0 && !published_initial_) {
      published_initial_ = true;
      publish_state(0);
      if (input_.mode() == StepMode::kLatest) rt_.ack(0, 0);
      return;
    }
    if (!realtime_ || k <= latest_tick_) return;
    latest_tick_ = k;
    tick_arrival_ns_[k % tick_arrival_ns_.size()] = {k, monotonic_ns()};
  }
  void stateful_step(std::uint64_t k, const In& input) {
    const std::int64_t start = monotonic_ns();
    if (input_.mode() == StepMode::kLatest) {
      // A free-running producer: state k over [t_{k-1}, t_k] with the latest input, on tick k.
      if (!guarded([&] { p_->update(k - 1, input); })) return;
      publish_state(k);
      rt_.ack(k, monotonic_ns() - start);
      return;
    }
    if (const auto& arrival = tick_arrival_ns_[k % tick_arrival_ns_.size()];
        realtime_ && arrival.first == k && arrival.second != 0) {
      // Tick k (the sampling instant of state k) arrived here before u_k: the latency of the
      // loop's three hops (tick to controller, command to actuator, delta to plant) and its work.
      rt_.record_state_to_delta(start - arrival.second);
    }
    if (k + 1 < steps_) {
      if (!guarded([&] { p_->update(k, input); })) return;
      publish_state(k + 1);  // data in flight: nobody uses it before tick k+1
    }
    rt_.ack(k, monotonic_ns() - start);
  }
  // Period n of a free-running stateful participant (a simulated rig): y(n dt) of its own clock,
  // after the state was advanced over the periods since the last one with the latest input.
  // Until the first input arrives the state is held (a real rig would hold its own initial
  // elevator). Only the copy of the input is taken under the schedule's lock, never a DDS write.
  void stateful_period(std::uint64_t n) {
    const std::int64_t period_start_ns = monotonic_ns();
    mock_die(n);
    if (input_.stopped()) return;
    const auto latest = input_.latest();
    if (n > 0 && latest) {
      rt_.latest_input_used(latest->arrival_ns, monotonic_ns());
      const std::uint64_t periods = n - rig_step_;  // > 1 after missed deadlines
      for (std::uint64_t i = 0; i < periods; ++i) {
        if (!guarded([&] { p_->update(rig_step_ + i, latest->sample); })) return;
      }
    }
    rig_step_ = n;
    if (!mock_filter(n)) return;
    mock_.delay(period_start_ns);
    publish_state(n);
  }

  // The producer's safe state reached this participant: not a step's input. A free-running
  // participant holds it from now on; in the barrier the run is over, nothing to do.
  bool safe_state_arrived(const In& input) {
    if (!InTopic::is_safe_state(input)) return false;
    if (input.stamp().run_id() != rt_.run_id() || !p_->invalid(input).empty()) return true;
    rt_.log().info("{} safe state: {}", InTopic::writer, InTopic::describe(input));
    if (rig_) input_.hold_latest(input);
    {
      std::lock_guard<std::mutex> lock(safe_mutex_);
      safe_received_ = true;
    }
    safe_cv_.notify_all();
    return true;
  }

  // The end of the run, however it ended: the participant's safe state, stamped the step after the
  // last one computed, delivered (bounded) before the participant goes.
  void go_safe() {
    using Safe = typename P::SafeSample;
    std::optional<SafeState<Safe>> safe;
    std::uint64_t step = 0;
    // No step runs meanwhile: the schedule's lock before the step's, as in a step.
    input_.exclusive([&](std::uint64_t next_step) {
      std::lock_guard<std::mutex> lock(step_mutex_);
      step = rig_ ? last_step_ + 1 : next_step;
      safe = p_->safe_state();
    });
    if (!safe) return;
    contract::stamp(safe->sample, rt_.run_id(), step, dt_ns_);
    contract::Topic<Safe>::mark_safe_state(safe->sample);
    auto& writer = std::get<0>(writers_);
    writer.write(safe->sample);
    const bool delivered = writer.wait_for_acknowledgments(std::chrono::milliseconds(300));
    rt_.log().info("safe state: {} ({}) sent as step {}{}",
                   contract::Topic<Safe>::describe(safe->sample), safe->what, step,
                   delivered ? "" : " (not acknowledged within 300 ms)");
    rt_.log().flush();  // the teardown that follows can crash inside Fast DDS after a peer died
  }

  // The mock rig's faults (free-running only): whether period n publishes.
  bool mock_filter(std::uint64_t n) { return mock_.publishes(n, dt_ns_, rt_.log()); }
  void mock_die(std::uint64_t n) { mock_.die_if_due(n, dt_ns_, rt_.log()); }

  NodeRuntime& rt_;
  std::unique_ptr<P> p_;
  const std::int64_t dt_ns_;
  const std::uint64_t steps_;
  const bool realtime_;
  MockRig mock_;  // set before the rig's thread starts; used on it only
  typename WritersOf<Outputs>::type writers_;
  StepInput<In, typename InTopic::PubSub> input_;
  const bool rig_;  // free-running: its samples are its own periods, no acks
  // A step at a time (the rig's thread and the end's safe state; in the barrier under the
  // schedule's lock too).
  std::mutex step_mutex_;
  std::uint64_t last_step_ = 0;
  // Stateful, under the schedule's lock (on_tick, stateful_step).
  bool published_initial_ = false;
  std::uint64_t latest_tick_ = 0;  // real time
  // (k, monotonic ns) of tick k's arrival, at k % 1024 (the chain may lag the ticks after a stall).
  std::array<std::pair<std::uint64_t, std::int64_t>, 1024> tick_arrival_ns_{};
  std::uint64_t rig_step_ = 0;  // the rig's own period (free-running only)
  // The producer's safe state reached this rig (the end hook waits for it).
  std::mutex safe_mutex_;
  std::condition_variable safe_cv_;
  bool safe_received_ = false;
};

// The main() of a participant: the node flags and the mock-rig faults, the runtime, the run
// configuration, `make` builds the participant from the run's scenario, the host runs it.
template <class P>
int run_participant_main(int argc, char** argv, const std::string& description,
                         const std::function<std::unique_ptr<P>(const Scenario&)>& make) {
  MockRigOptions mock;
  const std::string role = ParticipantHost<P>::role();
  return run_node_main(
      argc, argv, role, description,
      [&mock, &make, &role](NodeRuntime& rt, const Scenario& scenario) {
        if (mock.any() && !rt.free_running(role)) {
          throw RunRefused("--mock-* faults need a free-running " + role +
                           " (hil-run --mode realtime --free-running " + role + ")");
        }
        return std::shared_ptr<void>(
            std::make_shared<ParticipantHost<P>>(rt, make(scenario), scenario, mock.rig()));
      },
      [&mock](CLI::App& app) { add_mock_rig_options(app, mock); });
}

}  // namespace hil::common
