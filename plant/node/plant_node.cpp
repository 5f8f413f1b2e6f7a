// hil-plant: the aircraft (plant core, eq. 1) as a participant of a distributed run.
// Lockstep (docs/lockstep.md): publishes PlantState k = x(t_k); on ActuatorOutput k integrates
// eq. (1) over [t_k, t_k + dt] with delta_k held, publishes PlantState k+1 and acknowledges step k.
// Real time (docs/realtime.md): the same schedule; the plant also reads every tick, to measure the
// state-to-delta latency (tick k, the sampling instant of x(t_k), to delta_k's arrival). With a
// free-running actuator: on tick k integrates [t_{k-1}, t_k] with the latest delta, publishes
// PlantState k and acks k. Free-running itself (a simulated rig): its own loop at dt on its own
// wall clock, integrating with the latest delta and stamping its own samples.
#include <time.h>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <mutex>
#include <random>

#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/node.hpp"
#include "hil/common/step.hpp"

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
        rig_(runtime.free_running(names::kPlant)),
        rig_actuator_(runtime.free_running(names::kActuator)) {
    auto& p = rt_.participant();
    state_writer_ = p.make_writer<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState,
                                                                              rt_.data_qos());
    output_reader_ = p.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        topics::kActuatorOutput, rt_.data_qos(),
        [this](const hil::ActuatorOutput& output, const hdds::SampleInfo& info) {
          on_output(output, info);
        });
    // Lockstep: only the start (tick 0) matters to the plant; later states follow its own
    // integration. Real time: every tick (the latency is measured from it). A rig: none.
    rt_.subscribe_ticks([this](const hil::ClockTick& tick) { on_tick(tick); }, realtime_ && !rig_);
    if (rig_ || rig_actuator_) {
      rt_.watch_latest_input(topics::kActuatorOutput, names::kActuator,
                             scenario.watchdog.output_max_age_periods,
                             scenario.watchdog.rig_silence_s);
    }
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
      if (output_reader_.matched_count() < 1) {
        missing += (missing.empty() ? "" : ", ") + std::string("actuator writing ") +
                   topics::kActuatorOutput;
      }
      return missing;
    });
  }

  // Called before the rig thread starts (after READY would race tick 0; before is harmless: the
  // loop waits for tick 0).
  void start_rig(const MockRig& mock) {
    mock_ = mock;
    if (rig_) rt_.start_free_running([this](std::uint64_t n) { free_running_period(n); });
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

  void on_tick(const hil::ClockTick& tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t k = tick.stamp().step();
    if (rig_) return;  // a rig publishes on its own clock
    if (k == 0 && !published_initial_) {
      published_initial_ = true;
      publish_state(0);
      if (rig_actuator_) rt_.ack(0, 0);
      return;
    }
    if (!realtime_ || k <= latest_tick_) return;
    latest_tick_ = k;
    tick_arrival_ns_[k % tick_arrival_ns_.size()] = {k, monotonic_ns()};
    if (rig_actuator_) step_on_latest_delta();
  }

  // Real time with a free-running actuator: state k over [t_{k-1}, t_k] with the latest delta.
  void step_on_latest_delta() {
    while (!ended_ && next_step_ + 1 <= latest_tick_ && next_step_ + 1 < steps_) {
      if (!have_delta_) return;  // no delta from the rig yet: the step waits (an overrun)
      const auto start = monotonic_ns();
      rt_.latest_input_used(delta_arrival_ns_, start);
      const std::uint64_t k = ++next_step_;
      if (!integrate(k - 1, latest_delta_)) return;
      publish_state(k);
      rt_.ack(k, monotonic_ns() - start);
    }
  }

  // One step of eq. (1) over [t_k, t_k + dt]; false (and the run fails) if the state ran away.
  bool integrate(std::uint64_t k, double delta_rad) {
    plant_.step(step_time_s(k, dt_ns_), dt_s_, delta_rad);
    if (hil::plant::state_runaway(plant_.state())) {
      ended_ = true;
      rt_.fail("diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k + 1));
      return false;
    }
    return true;
  }

  bool delta_in_range(const hil::ActuatorOutput& output, const hdds::SampleInfo& info) {
    if (!std::isfinite(output.delta_rad()) || std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
      rt_.reject(
          topics::kActuatorOutput, info,
          "delta_rad " + std::to_string(output.delta_rad()) + " is not finite or beyond 90 deg");
      return false;
    }
    return true;
  }

  void on_output(const hil::ActuatorOutput& output, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if ((output.status() & hil::actuator::kSafeState) != 0u) {
      // The actuator's safe command at the end of the run: not a step's output. A free-running
      // plant (a rig) holds it from now on; in the barrier the run is over, nothing to do.
      if (output.stamp().run_id() != rt_.run_id() || !std::isfinite(output.delta_rad()) ||
          std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
        return;
      }
      rt_.log().info("actuator safe state: delta {:.6g} deg",
                     output.delta_rad() * 180.0 / 3.14159265358979323846);
      if (rig_) latest_delta_ = output.delta_rad();
      return;
    }
    if (rig_ || rig_actuator_) {
      // The latest sample counts, whichever step it names.
      const auto last = have_delta_ ? std::optional<std::uint64_t>(delta_step_) : std::nullopt;
      const bool accepted =
          rig_actuator_
              ? rt_.accept_rig_stamp(output.stamp(), topics::kActuatorOutput, info, last)
              : rt_.accept_stamp(output.stamp(), topics::kActuatorOutput, info, std::nullopt);
      if (!accepted || !delta_in_range(output, info)) return;
      if (!rt_.accept_writer(topics::kActuatorOutput, info)) return;
      latest_delta_ = output.delta_rad();
      delta_step_ = output.stamp().step();
      delta_arrival_ns_ = monotonic_ns();
      rt_.latest_input_arrived(delta_arrival_ns_);
      have_delta_ = true;
      if (rig_actuator_) step_on_latest_delta();
      return;
    }
    if (!rt_.accept_stamp(output.stamp(), topics::kActuatorOutput, info, next_step_)) return;
    if (!delta_in_range(output, info)) return;
    if (!rt_.accept_writer(topics::kActuatorOutput, info)) return;
    const auto start = monotonic_ns();
    const std::uint64_t k = next_step_++;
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
  // The lock covers only the copy of the input, never a DDS write (see the controller's); only this
  // thread integrates and publishes in a free-running plant.
  void free_running_period(std::uint64_t n) {
    const std::int64_t period_start_ns = monotonic_ns();
    if (mock_.die_at_ns >= 0 && static_cast<std::int64_t>(n) * dt_ns_ >= mock_.die_at_ns) {
      rt_.log().warn("mock rig: dying at period {} (--mock-die-at-s)", n);
      rt_.log().flush();
      std::raise(SIGKILL);  // a rig that dies: no status, no goodbye
    }
    double delta_rad;
    std::int64_t arrival_ns;
    bool have_delta;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (ended_) return;
      delta_rad = latest_delta_;
      arrival_ns = delta_arrival_ns_;
      have_delta = have_delta_;
    }
    if (n > 0 && have_delta) {
      rt_.latest_input_used(arrival_ns, monotonic_ns());
      const std::uint64_t periods = n - rig_step_;  // > 1 after missed deadlines
      for (std::uint64_t i = 0; i < periods; ++i) {
        if (!integrate(rig_step_ + i, delta_rad)) return;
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
  hdds::Writer<hil::PlantState, hil::PlantStatePubSubType> state_writer_;
  hdds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_reader_;
  const bool realtime_, rig_, rig_actuator_;
  std::mutex mutex_;
  std::uint64_t next_step_ = 0;
  bool published_initial_ = false;
  std::atomic<bool> ended_{false};  // the rig thread sets it outside the lock
  // Real time.
  std::uint64_t latest_tick_ = 0;
  // (k, monotonic ns) of tick k's arrival, at k % 1024 (the chain may lag the ticks after a stall).
  std::array<std::pair<std::uint64_t, std::int64_t>, 1024> tick_arrival_ns_{};
  // Latest-sample input (a free-running actuator, or this plant free-running).
  double latest_delta_ = 0.0;
  std::uint64_t delta_step_ = 0;
  std::int64_t delta_arrival_ns_ = 0;
  bool have_delta_ = false;
  std::uint64_t rig_step_ = 0;
  // The mock rig's faults (free-running only; set before the rig thread starts).
  MockRig mock_;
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
        node->start_rig(mock.rig());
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
