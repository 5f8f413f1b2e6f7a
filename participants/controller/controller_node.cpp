// hil-controller: the control law (controller core) as a participant of a distributed run
// (docs/lockstep.md, docs/realtime.md). Its step k: u_k from PlantState k, publishes
// ActuatorCommand k, Reference k and ControllerDiagnostics k, then acks k. When step k runs is the
// shared schedule's (StepInput, docs/lockstep.md "The node interface"): with both tick k and
// PlantState k in the barrier; on tick k from the latest state with a free-running plant; holding
// later states with a free-running actuator; on its own clock when it is the rig. The core's guard
// keeps every command finite.
#include <cmath>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ControllerDiagnostics.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/Reference.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/common/step.hpp"
#include "hil/framework/node.hpp"
#include "hil/framework/step_input.hpp"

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
        input_(runtime, input_spec(scenario)),
        rig_(input_.mode() == StepMode::kOwnClock) {
    auto& p = rt_.participant();
    command_writer_ = p.make_writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        topics::kActuatorCommand, rt_.data_qos());
    reference_writer_ =
        p.make_writer<hil::Reference, hil::ReferencePubSubType>(topics::kReference, rt_.data_qos());
    diagnostics_writer_ =
        p.make_writer<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
            topics::kDiagnostics, rt_.data_qos());
    input_.start();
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
      if (input_.matched_writers() < 1) add(std::string("plant writing ") + topics::kPlantState);
      if (recorder && diagnostics_writer_.matched_reliable_count() < 1)
        add(std::string("recorder reading ") + topics::kDiagnostics);
      return missing;
    });
  }

 private:
  // The input: PlantState, joined with the grant (the controller is the first of the step's chain).
  StepInputSpec<hil::PlantState> input_spec(const Scenario& scenario) {
    StepInputSpec<hil::PlantState> spec;
    spec.topic = topics::kPlantState;
    spec.producer = names::kPlant;
    spec.joins_ticks = true;
    spec.max_age_periods = scenario.watchdog.state_max_age_periods;
    spec.silence_s = scenario.watchdog.rig_silence_s;
    spec.invalid = [](const hil::PlantState& state) -> std::string {
      for (const double v : {state.gamma_rad(), state.theta_rad(), state.q_radps()}) {
        if (!std::isfinite(v) || std::fabs(v) > kMaxAngleRad) {
          return "non-finite or out-of-range state value " + std::to_string(v);
        }
      }
      return "";
    };
    spec.update = [this](std::uint64_t k, const hil::PlantState& state) {
      compute(k, state, monotonic_ns());
    };
    return spec;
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
  hdds::Writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> command_writer_;
  hdds::Writer<hil::Reference, hil::ReferencePubSubType> reference_writer_;
  hdds::Writer<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>
      diagnostics_writer_;
  StepInput<hil::PlantState, hil::PlantStatePubSubType> input_;
  const bool rig_;  // this controller is free-running: its samples are its own periods, no acks
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(
      argc, argv, names::kController, "hil-controller: the control law as a lockstep participant",
      [](NodeRuntime& rt, const Scenario& scenario) {
        return std::shared_ptr<void>(std::make_shared<ControllerNode>(rt, scenario));
      });
}
