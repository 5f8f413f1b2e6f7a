// hil-controller: the control law (controller core) as a participant of a distributed run.
// Lockstep and real time (docs/lockstep.md, docs/realtime.md): computes u_k when it has both tick k
// and PlantState k; publishes ActuatorCommand k, Reference k and ControllerDiagnostics k, then acks
// k. With a free-running plant (a rig): on tick k, from the latest PlantState, whose age is
// measured. Free-running itself: its own loop at dt on its own wall clock, from the latest state,
// stamping its own samples. The core's guard keeps every command finite.
#include <cmath>
#include <map>
#include <mutex>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ControllerDiagnostics.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/Reference.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/common/node.hpp"
#include "hil/common/step.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;

class ControllerNode {
 public:
  ControllerNode(NodeRuntime& runtime, const Scenario& scenario)
      : rt_(runtime),
        controller_(make_controller(scenario)),
        reference_(scenario.reference),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9),
        rig_(runtime.free_running(names::kController)),
        latest_state_(rig_ || runtime.free_running(names::kPlant)),
        queue_ahead_(!latest_state_ && runtime.free_running(names::kActuator)) {
    auto& p = rt_.participant();
    command_writer_ = p.make_writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        topics::kActuatorCommand, rt_.data_qos());
    reference_writer_ =
        p.make_writer<hil::Reference, hil::ReferencePubSubType>(topics::kReference, rt_.data_qos());
    diagnostics_writer_ =
        p.make_writer<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
            topics::kDiagnostics, rt_.data_qos());
    state_reader_ = p.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
        topics::kPlantState, rt_.data_qos(),
        [this](const hil::PlantState& state, const hdds::SampleInfo& info) {
          on_state(state, info);
        });
    rt_.subscribe_ticks([this](const hil::ClockTick& tick) { on_tick(tick); }, !rig_);
    if (latest_state_) {
      rt_.watch_latest_input(topics::kPlantState, names::kPlant,
                             scenario.watchdog.state_max_age_periods,
                             scenario.watchdog.rig_silence_s);
    }
    bool recorder = false;
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) recorder = true;
    }
    // The actuator reads the commands; the recorder reads the diagnostics (they carry u and
    // gamma_d). Reliable readers only: a best-effort observer (hil-monitor)
    // matching first must not make this node READY before a consumer of the run is matched.
    rt_.set_peer_check([this, recorder]() -> std::string {
      std::string missing;
      auto add = [&](const std::string& what) { missing += (missing.empty() ? "" : ", ") + what; };
      if (command_writer_.matched_reliable_count() < 1)
        add(std::string("actuator reading ") + topics::kActuatorCommand);
      if (state_reader_.matched_count() < 1)
        add(std::string("plant writing ") + topics::kPlantState);
      if (recorder && diagnostics_writer_.matched_reliable_count() < 1)
        add(std::string("recorder reading ") + topics::kDiagnostics);
      return missing;
    });
    if (rig_) rt_.start_free_running([this](std::uint64_t n) { free_running_period(n); });
  }

 private:
  void on_tick(const hil::ClockTick& tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (rig_) return;  // a rig runs on its own clock
    if (!have_tick_ || tick.stamp().step() > latest_tick_) {
      latest_tick_ = tick.stamp().step();
      have_tick_ = true;
    }
    compute_ready_steps();
  }

  void on_state(const hil::PlantState& state, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (latest_state_) {
      // The latest sample counts, whichever step it names (a rig stamps its own).
      const auto last =
          have_state_ ? std::optional<std::uint64_t>(state_.stamp().step()) : std::nullopt;
      if (!rt_.accept_rig_stamp(state.stamp(), topics::kPlantState, info, last)) return;
    } else if (queue_ahead_) {
      // A free-running actuator: the plant steps on ticks and can run ahead of this controller.
      if (!rt_.accept_stamp(state.stamp(), topics::kPlantState, info, std::nullopt)) return;
      const std::uint64_t step = state.stamp().step();
      if (step < next_step_ || step >= next_step_ + kQueueDepth || queued_.count(step) != 0u) {
        rt_.reject(topics::kPlantState, info,
                   "step " + std::to_string(step) + " outside [" + std::to_string(next_step_) +
                       ", " + std::to_string(next_step_ + kQueueDepth) + ") or repeated");
        return;
      }
    } else if (!rt_.accept_stamp(state.stamp(), topics::kPlantState, info, next_step_)) {
      return;
    }
    for (const double v : {state.gamma_rad(), state.theta_rad(), state.q_radps()}) {
      if (!std::isfinite(v) || std::fabs(v) > kMaxAngleRad) {
        rt_.reject(topics::kPlantState, info,
                   "non-finite or out-of-range state value " + std::to_string(v));
        return;
      }
    }
    if (!rt_.accept_writer(topics::kPlantState, info)) return;
    if (queue_ahead_) {
      queued_[state.stamp().step()] = state;
    } else {
      state_ = state;
      state_arrival_ns_ = monotonic_ns();
      if (latest_state_) rt_.latest_input_arrived(state_arrival_ns_);
      have_state_ = true;
    }
    if (!rig_) compute_ready_steps();
  }

  // Step k runs when tick k and PlantState k are both here (in either order); with a free-running
  // plant, on tick k from the latest state.
  void compute_ready_steps() {
    if (queue_ahead_) {
      while (have_tick_ && latest_tick_ >= next_step_ && !queued_.empty() &&
             queued_.begin()->first == next_step_) {
        state_ = queued_.begin()->second;
        queued_.erase(queued_.begin());
        const auto start = monotonic_ns();
        compute(next_step_++, state_, start);
      }
      return;
    }
    while (have_state_ && have_tick_ && latest_tick_ >= next_step_) {
      const auto start = monotonic_ns();
      if (latest_state_) rt_.latest_input_used(state_arrival_ns_, start);
      const std::uint64_t k = next_step_++;
      if (!latest_state_) have_state_ = false;
      compute(k, state_, start);
      if (!latest_state_) return;
      if (!have_tick_ || latest_tick_ < next_step_) return;
      // Behind the ticks (an overrun): each missed step still gets its own command, in order.
    }
  }

  // A free-running controller: period n computes u(n dt) of its own clock from the latest state.
  // The lock covers only the copy of the input: never hold it across a DDS write, which a listener
  // thread (blocked on the lock) may be needed for.
  void free_running_period(std::uint64_t n) {
    hil::PlantState state;
    std::int64_t arrival_ns;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!have_state_) return;  // nothing measured yet: no command
      state = state_;
      arrival_ns = state_arrival_ns_;
    }
    const auto start = monotonic_ns();
    rt_.latest_input_used(arrival_ns, start);
    compute(n, state, start);
  }

  // u_k from `state`, stamped step k (t_k = k dt); publishes command, reference and diagnostics.
  void compute(std::uint64_t k, const hil::PlantState& state, std::int64_t start) {
    hil::StepStamp stamp;
    stamp.run_id(rt_.run_id());
    stamp.step(k);
    stamp.t_ns(static_cast<std::int64_t>(k) * dt_ns_);
    const double t_s = step_time_s(k, dt_ns_);
    hil::controller::Measurement m{};
    m.t_s = t_s;
    m.gamma_rad = state.gamma_rad();
    m.theta_rad = state.theta_rad();
    m.q_radps = state.q_radps();
    m.reference = hil::controller::reference_at(reference_, t_s);
    const double u = controller_->step(m, dt_s_);
    const hil::controller::Diagnostics& d = controller_->diagnostics();

    hil::ActuatorCommand command;
    command.stamp(stamp);
    command.u_rad(u);
    command.guard_flags(d.guard_flags);
    command_writer_.write(command);

    hil::Reference reference;
    reference.stamp(stamp);
    reference.gamma_d_rad(m.reference.gamma_d_rad);
    reference.gamma_d_dot_radps(m.reference.gamma_d_dot_radps);
    reference.gamma_d_ddot_radps2(m.reference.gamma_d_ddot_radps2);
    reference_writer_.write(reference);

    hil::ControllerDiagnostics diag;
    diag.stamp(stamp);
    diag.gamma_d_rad(m.reference.gamma_d_rad);
    diag.e1_rad(d.e1_rad);
    diag.e2_rad(d.e2_rad);
    diag.e3_radps(d.e3_radps);
    diag.alpha1_rad(d.alpha1_rad);
    diag.alpha2_radps(d.alpha2_radps);
    diag.alpha2f_rad(d.alpha2f_rad);
    diag.alpha3f_radps(d.alpha3f_radps);
    diag.alpha2f_dot_radps(d.alpha2f_dot_radps);
    diag.alpha3f_dot_radps2(d.alpha3f_dot_radps2);
    diag.w1_norm(d.w1_norm);
    diag.w2_norm(d.w2_norm);
    diag.w3_norm(d.w3_norm);
    diag.delta_hat1(d.delta_hat1);
    diag.delta_hat2(d.delta_hat2);
    diag.delta_hat3(d.delta_hat3);
    diag.zeta(d.zeta);
    diag.nussbaum(d.nussbaum);
    diag.u_unguarded_rad(d.u_unguarded_rad);
    diag.u_rad(d.u_rad);
    diag.guard_flags(d.guard_flags);
    const std::int64_t compute_ns = monotonic_ns() - start;
    diag.compute_ns(compute_ns);
    diagnostics_writer_.write(diag);
    if (!rig_) rt_.ack(k, compute_ns);
  }

  static constexpr double kMaxAngleRad = 3.14159265358979323846 / 2.0;

  NodeRuntime& rt_;
  std::unique_ptr<hil::controller::Controller> controller_;
  const hil::controller::ReferenceParams reference_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  const bool rig_;           // this controller is free-running
  const bool latest_state_;  // use the latest PlantState (a free-running plant, or this rig)
  const bool queue_ahead_;   // hold states of later steps (a free-running actuator)
  static constexpr std::uint64_t kQueueDepth = 64;
  std::map<std::uint64_t, hil::PlantState> queued_;
  hdds::Writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> command_writer_;
  hdds::Writer<hil::Reference, hil::ReferencePubSubType> reference_writer_;
  hdds::Writer<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>
      diagnostics_writer_;
  hdds::Reader<hil::PlantState, hil::PlantStatePubSubType> state_reader_;
  std::mutex mutex_;
  std::uint64_t next_step_ = 0;
  std::uint64_t latest_tick_ = 0;
  bool have_tick_ = false;
  bool have_state_ = false;
  hil::PlantState state_;
  std::int64_t state_arrival_ns_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(
      argc, argv, names::kController, "hil-controller: the control law as a lockstep participant",
      [](NodeRuntime& rt, const Scenario& scenario) {
        return std::shared_ptr<void>(std::make_shared<ControllerNode>(rt, scenario));
      });
}
