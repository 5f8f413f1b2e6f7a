// hil-controller: the control law (controller core) as a participant of a distributed run
// (docs/lockstep.md, docs/realtime.md). Its step k: u_k from PlantState k, out as ActuatorCommand
// k, Reference k and ControllerDiagnostics k. When a step runs (with the grant in the barrier, on
// tick k from a free-running plant's latest state, holding later states with a free-running
// actuator, on its own clock as a rig), the stamps and the acks are the participant host's
// (hil/framework/participant_host.hpp). The core's guard keeps every command finite.
#include <cmath>

#include "hil/framework/participant_host.hpp"

namespace {

using namespace hil::common;

class Controller final : public FeedthroughParticipant<hil::PlantState, hil::ActuatorCommand,
                                                       hil::Reference, hil::ControllerDiagnostics> {
 public:
  explicit Controller(const Scenario& scenario)
      : controller_(make_controller(scenario)),
        reference_(scenario.reference),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9) {}

  std::string invalid(const hil::PlantState& state) const override {
    for (const double v : {state.gamma_rad(), state.theta_rad(), state.q_radps()}) {
      if (!std::isfinite(v) || std::fabs(v) > kMaxAngleRad) {
        return "non-finite or out-of-range state value " + std::to_string(v);
      }
    }
    return "";
  }

  Outputs step(std::uint64_t k, const hil::PlantState& state) override {
    const double t_s = step_time_s(k, dt_ns_);
    hil::controller::Measurement m{};
    m.t_s = t_s;
    m.gamma_rad = state.gamma_rad();
    m.theta_rad = state.theta_rad();
    m.q_radps = state.q_radps();
    m.reference = hil::controller::reference_at(reference_, t_s);
    const double u = controller_->step(m, dt_s_);
    const hil::controller::Diagnostics& d = controller_->diagnostics();

    Outputs out;
    auto& [command, reference, diag] = out;
    command.u_rad(u);
    command.guard_flags(d.guard_flags);
    reference.gamma_d_rad(m.reference.gamma_d_rad);
    reference.gamma_d_dot_radps(m.reference.gamma_d_dot_radps);
    reference.gamma_d_ddot_radps2(m.reference.gamma_d_ddot_radps2);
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
    return out;
  }

 private:
  static constexpr double kMaxAngleRad = 3.14159265358979323846 / 2.0;

  std::unique_ptr<hil::controller::Controller> controller_;
  const hil::controller::ReferenceParams reference_;
  const std::int64_t dt_ns_;
  const double dt_s_;
};

}  // namespace

int main(int argc, char** argv) {
  return run_participant_main<Controller>(
      argc, argv, "hil-controller: the control law as a lockstep participant",
      [](const Scenario& scenario) { return std::make_unique<Controller>(scenario); });
}
