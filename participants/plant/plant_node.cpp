// hil-plant: the aircraft (plant core, eq. 1) as a participant of a distributed run
// (docs/lockstep.md, docs/realtime.md). It publishes PlantState 0 = x(t_0) on tick 0; its step k in
// the barrier: on ActuatorOutput k integrates eq. (1) over [t_k, t_k + dt] with delta_k held,
// publishes PlantState k+1 and acknowledges k. When a step runs is the shared schedule's
// (StepInput, docs/lockstep.md "The node interface"). With a free-running actuator its step k runs
// on tick k: [t_{k-1}, t_k] with the latest delta, PlantState k, ack k. In real time it also reads
// every tick, to measure the state-to-delta latency (tick k, the sampling instant of x(t_k), to
// delta_k's arrival). Free-running itself (a simulated rig): its own loop at dt on its own wall
// clock, integrating with the latest delta and stamping its own samples.
#include <time.h>
#include <array>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <mutex>
#include <random>

#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/step.hpp"
#include "hil/framework/node.hpp"
#include "hil/framework/step_input.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;

// The faults of hil-plant as a mock rig (free-running only): what a real rig does to a loop, so
// every watchdog has a test without hardware. Times are the rig's own (n dt).
struct MockRig {
  std::int64_t latency_ns = 0;     // each state leaves this long after its period began ...
  std::int64_t jitter_ns = 0;      // ... plus a uniform 0..jitter
  std::uint64_t drop_every = 0;    // every Nth period publishes nothing (0: none)
  std::int64_t freeze_at_ns = -1;  // from this rig time on nothing is published (heartbeat alive)
  std::int64_t stall_at_ns = -1;   // from this rig time nothing is published for stall_ns
  std::int64_t stall_ns = 0;       // (a hiccup: then the rig goes on)
  std::int64_t die_at_ns = -1;     // at this rig time the process kills itself (SIGKILL)
};
struct MockRigOptions {
  double latency_us = 0, jitter_us = 0, freeze_at_s = -1, die_at_s = -1, stall_at_s = -1,
         stall_ms = 0;
  std::uint64_t drop_every = 0;
  bool any() const {
    return latency_us > 0 || jitter_us > 0 || freeze_at_s >= 0 || die_at_s >= 0 || drop_every > 0 ||
           stall_at_s >= 0;
  }
  MockRig rig() const {
    MockRig m;
    m.latency_ns = static_cast<std::int64_t>(latency_us * 1e3);
    m.jitter_ns = static_cast<std::int64_t>(jitter_us * 1e3);
    m.drop_every = drop_every;
    m.freeze_at_ns = freeze_at_s < 0 ? -1 : static_cast<std::int64_t>(freeze_at_s * 1e9);
    m.die_at_ns = die_at_s < 0 ? -1 : static_cast<std::int64_t>(die_at_s * 1e9);
    m.stall_at_ns = stall_at_s < 0 ? -1 : static_cast<std::int64_t>(stall_at_s * 1e9);
    m.stall_ns = static_cast<std::int64_t>(stall_ms * 1e6);
    return m;
  }
};

class PlantNode {
 public:
  PlantNode(NodeRuntime& runtime, const Scenario& scenario)
      : rt_(runtime),
        plant_(make_plant(scenario)),
        d_w_(scenario.d_w),
        d_n_(scenario.d_n),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9),
        steps_(scenario.steps()),
        realtime_(runtime.realtime()),
        input_(runtime, input_spec(scenario)) {
    state_writer_ = rt_.participant().make_writer<hil::PlantState, hil::PlantStatePubSubType>(
        topics::kPlantState, rt_.data_qos());
    // Readers of PlantState in this run: the controller, and the recorder if it is in the
    // barrier. Reliable readers only: a best-effort observer (hil-monitor) matching first must not
    // make this node READY before a consumer of the run is matched (it would lose step 0).
    std::size_t readers = 1;
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) ++readers;
    }
    rt_.set_peer_check([this, readers]() -> std::string {
      std::string missing;
      if (const std::size_t n = state_writer_.matched_reliable_count(); n < readers) {
        missing = std::string(readers > 1 ? "controller and recorder" : "controller") +
                  " reading " + topics::kPlantState + " (" + std::to_string(n) + " of " +
                  std::to_string(readers) + " reliable readers)";
      }
      if (input_.matched_writers() < 1) {
        missing += (missing.empty() ? "" : ", ") + std::string("actuator writing ") +
                   topics::kActuatorOutput;
      }
      return missing;
    });
  }

  // Starts the input (and the rig thread, if free-running) once the mock faults are set: the rig's
  // period reads them. Before READY (after would race tick 0; before is harmless: the rig's loop
  // waits for tick 0).
  void start(const MockRig& mock) {
    mock_ = mock;
    input_.start();
    if (input_.mode() == StepMode::kOwnClock && !rt_.free_running(names::kActuator)) {
      // A plant rig next to the actuator of the barrier: both see TICK_STOP, and the actuator
      // sends its safe state only then. Ending at once would race it (a loaded machine let the
      // rig exit 12 ms before the sample was sent): wait a bounded second for it.
      rt_.set_end_hook([this] {
        std::unique_lock<std::mutex> lock(safe_mutex_);
        if (!safe_cv_.wait_for(lock, std::chrono::seconds(1), [this] { return safe_received_; }))
          rt_.log().warn("no safe state from the actuator within 1 s of the end");
      });
    }
  }

 private:
  void publish_state(std::uint64_t step) {
    const hil::plant::State& x = plant_.state();
    const double t_s = step_time_s(step, dt_ns_);
    hil::PlantState s;
    s.stamp().run_id(rt_.run_id());
    s.stamp().step(step);
    s.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
    s.gamma_rad(x.gamma_rad);
    s.theta_rad(x.theta_rad);
    s.q_radps(x.q_radps);
    s.alpha_rad(x.theta_rad - x.gamma_rad);
    s.d_w_radps(d_w_.value(t_s));
    s.d_n_radps2(d_n_.value(t_s));
    state_writer_.write(s);
  }

  // The input: ActuatorOutput. In the barrier delta_k is the grant of step k (the actuator
  // computed it once granted); only tick 0 (state 0) and, in real time, the ticks' arrival times
  // are the plant's own.
  StepInputSpec<hil::ActuatorOutput> input_spec(const Scenario& scenario) {
    StepInputSpec<hil::ActuatorOutput> spec;
    spec.topic = topics::kActuatorOutput;
    spec.producer = names::kActuator;
    spec.max_age_periods = scenario.watchdog.output_max_age_periods;
    spec.silence_s = scenario.watchdog.rig_silence_s;
    spec.invalid = [](const hil::ActuatorOutput& output) -> std::string {
      if (!std::isfinite(output.delta_rad()) || std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
        return "delta_rad " + std::to_string(output.delta_rad()) +
               " is not finite or beyond 90 deg";
      }
      return "";
    };
    spec.update = [this](std::uint64_t k, const hil::ActuatorOutput& output) { update(k, output); };
    spec.not_a_step = [this](const hil::ActuatorOutput& output, const hdds::SampleInfo&) {
      return safe_state(output);
    };
    spec.on_tick = [this](std::uint64_t k) { on_tick(k); };
    spec.every_tick = realtime_;  // the latency is measured from every tick
    spec.first_latest_step = 1;   // state 0 goes out on tick 0, before any delta
    spec.own_clock_barrier_stamps = true;
    spec.own_period = [this](std::uint64_t n) { free_running_period(n); };
    return spec;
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

  // One step of eq. (1) over [t_k, t_k + dt]; false (and the run fails) if the state ran away.
  bool integrate(std::uint64_t k, double delta_rad) {
    plant_.step(step_time_s(k, dt_ns_), dt_s_, delta_rad);
    if (hil::plant::state_runaway(plant_.state())) {
      input_.stop();
      rt_.fail("diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k + 1));
      return false;
    }
    return true;
  }

  // The actuator's safe command at the end of the run: not a step's output. A free-running plant
  // (a rig) holds it from now on; in the barrier the run is over, nothing to do.
  bool safe_state(const hil::ActuatorOutput& output) {
    if ((output.status() & hil::actuator::kSafeState) == 0u) return false;
    if (output.stamp().run_id() != rt_.run_id() || !std::isfinite(output.delta_rad()) ||
        std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
      return true;
    }
    rt_.log().info("actuator safe state: delta {:.6g} deg",
                   output.delta_rad() * 180.0 / 3.14159265358979323846);
    if (input_.mode() == StepMode::kOwnClock) input_.hold_latest(output);
    {
      std::lock_guard<std::mutex> lock(safe_mutex_);
      safe_received_ = true;
    }
    safe_cv_.notify_all();
    return true;
  }

  void update(std::uint64_t k, const hil::ActuatorOutput& output) {
    const auto start = monotonic_ns();
    if (input_.mode() == StepMode::kLatest) {
      // A free-running actuator: state k over [t_{k-1}, t_k] with the latest delta, on tick k.
      if (!integrate(k - 1, output.delta_rad())) return;
      publish_state(k);
      rt_.ack(k, monotonic_ns() - start);
      return;
    }
    if (const auto& arrival = tick_arrival_ns_[k % tick_arrival_ns_.size()];
        realtime_ && arrival.first == k && arrival.second != 0) {
      // Tick k (the sampling instant of state k) arrived here before delta_k: the latency of the
      // loop's three hops (tick to controller, command to actuator, delta to plant) and its work.
      rt_.record_state_to_delta(start - arrival.second);
    }
    if (k + 1 < steps_) {
      if (!integrate(k, output.delta_rad())) return;
      publish_state(k + 1);  // data in flight: nobody uses it before tick k+1
    }
    rt_.ack(k, monotonic_ns() - start);
  }

  // A free-running plant (a simulated rig): period n publishes x(n dt) of its own clock,
  // integrated over the last period with the latest delta. Until the first delta arrives the state
  // is held (a real rig would hold its own initial elevator).
  // Only the copy of the input is taken under the schedule's lock, never a DDS write (a listener
  // thread blocked on it may be what the write needs); only this thread integrates and publishes
  // in a free-running plant.
  void free_running_period(std::uint64_t n) {
    const std::int64_t period_start_ns = monotonic_ns();
    if (mock_.die_at_ns >= 0 && static_cast<std::int64_t>(n) * dt_ns_ >= mock_.die_at_ns) {
      rt_.log().warn("mock rig: dying at period {} (--mock-die-at-s)", n);
      rt_.log().flush();
      std::raise(SIGKILL);  // a rig that dies: no status, no goodbye
    }
    if (input_.stopped()) return;  // diverged
    const auto latest = input_.latest();
    if (n > 0 && latest) {
      rt_.latest_input_used(latest->arrival_ns, monotonic_ns());
      const std::uint64_t periods = n - rig_step_;  // > 1 after missed deadlines
      for (std::uint64_t i = 0; i < periods; ++i) {
        if (!integrate(rig_step_ + i, latest->sample.delta_rad())) return;
      }
    }
    rig_step_ = n;
    if (mock_.freeze_at_ns >= 0 && static_cast<std::int64_t>(n) * dt_ns_ >= mock_.freeze_at_ns) {
      if (!mock_frozen_) rt_.log().warn("mock rig: frozen from period {} (--mock-freeze-at-s)", n);
      mock_frozen_ = true;  // alive (heartbeat goes on) but publishing nothing: a frozen rig
      return;
    }
    if (const std::int64_t t = static_cast<std::int64_t>(n) * dt_ns_;
        mock_.stall_at_ns >= 0 && t >= mock_.stall_at_ns &&
        t < mock_.stall_at_ns + mock_.stall_ns) {
      if (!mock_stalled_) rt_.log().warn("mock rig: stalled from period {} (--mock-stall-at-s)", n);
      mock_stalled_ = true;
      return;  // a hiccup: nothing published for stall_ms, then the rig goes on
    }
    if (mock_.drop_every > 0 && n % mock_.drop_every == mock_.drop_every - 1) return;  // dropped
    if (mock_.latency_ns > 0 || mock_.jitter_ns > 0) {
      // The rig's own latency: the sample leaves latency + U(0, jitter) after the period began.
      const std::int64_t jitter = mock_.jitter_ns > 0 ? std::uniform_int_distribution<std::int64_t>(
                                                            0, mock_.jitter_ns)(mock_random_)
                                                      : 0;
      const std::int64_t until = period_start_ns + mock_.latency_ns + jitter;
      timespec ts{static_cast<time_t>(until / 1'000'000'000),
                  static_cast<long>(until % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
    }
    publish_state(n);
  }

  static constexpr double kMaxDeflectionRad = 3.14159265358979323846 / 2.0;

  NodeRuntime& rt_;
  hil::plant::LongitudinalPlant plant_;
  const hil::plant::Disturbance d_w_, d_n_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  const std::uint64_t steps_;
  const bool realtime_;
  hdds::Writer<hil::PlantState, hil::PlantStatePubSubType> state_writer_;
  StepInput<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> input_;
  // Under the schedule's lock (on_tick, update).
  bool published_initial_ = false;
  std::uint64_t latest_tick_ = 0;  // real time
  // (k, monotonic ns) of tick k's arrival, at k % 1024 (the chain may lag the ticks after a stall).
  std::array<std::pair<std::uint64_t, std::int64_t>, 1024> tick_arrival_ns_{};
  // The rig's own period (free-running only).
  std::uint64_t rig_step_ = 0;
  // The mock rig's faults (free-running only; set before the rig thread starts).
  MockRig mock_;
  // The actuator's safe state reached this rig (the end hook waits for it).
  std::mutex safe_mutex_;
  std::condition_variable safe_cv_;
  bool safe_received_ = false;
  bool mock_frozen_ = false;
  bool mock_stalled_ = false;
  std::mt19937_64 mock_random_{1};
};

}  // namespace

int main(int argc, char** argv) {
  MockRigOptions mock;
  return run_node_main(
      argc, argv, names::kPlant, "hil-plant: the aircraft plant as a lockstep participant",
      [&mock](NodeRuntime& rt, const Scenario& scenario) {
        if (mock.any() && !rt.free_running(names::kPlant)) {
          throw RunRefused(
              "--mock-* faults need a free-running plant (hil-run --mode realtime "
              "--free-running plant)");
        }
        auto node = std::make_unique<PlantNode>(rt, scenario);
        node->start(mock.rig());
        return std::shared_ptr<void>(std::move(node));
      },
      [&mock](CLI::App& app) {
        auto* group = app.add_option_group("mock rig",
                                           "faults of a free-running plant standing in for a rig "
                                           "(tests, docs/rig-integration.md)");
        group
            ->add_option("--mock-latency-us", mock.latency_us,
                         "each state is published this long after its period began")
            ->check(CLI::Range(0.0, 1e6));
        group
            ->add_option("--mock-jitter-us", mock.jitter_us,
                         "plus a uniform random 0..this (seeded: the same every run)")
            ->check(CLI::Range(0.0, 1e6));
        group
            ->add_option("--mock-drop-every", mock.drop_every, "every Nth period publishes nothing")
            ->check(CLI::Range(static_cast<std::uint64_t>(2), static_cast<std::uint64_t>(1000000)));
        group
            ->add_option("--mock-freeze-at-s", mock.freeze_at_s,
                         "from this rig time on publish nothing, heartbeat alive (a frozen rig)")
            ->check(CLI::Range(0.0, 1e5));
        group
            ->add_option("--mock-stall-at-s", mock.stall_at_s,
                         "from this rig time on publish nothing for --mock-stall-ms (a hiccup)")
            ->check(CLI::Range(0.0, 1e5));
        group->add_option("--mock-stall-ms", mock.stall_ms, "the length of that stall")
            ->check(CLI::Range(0.0, 1e7));
        group
            ->add_option("--mock-die-at-s", mock.die_at_s,
                         "at this rig time the process kills itself with SIGKILL (a dead rig)")
            ->check(CLI::Range(0.0, 1e5));
      });
}
