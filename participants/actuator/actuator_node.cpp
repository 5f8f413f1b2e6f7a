// hil-actuator: the actuator-nonlinearity emulator (actuator core) as a participant of a
// distributed run (docs/lockstep.md, docs/realtime.md). Its step k: delta_k = chain(u_{k -
// command_delay}) from ActuatorCommand k; ActuatorOutput k carries delta_{k - output_delay}, the
// value the plant holds over step k. However the run ends, its safe state goes out last. When a
// step runs, the stamps, the acks and the safe state's delivery are the participant host's
// (hil/framework/participant_host.hpp).
#include <cmath>

#include "hil/framework/participant_host.hpp"

namespace {

using namespace hil::common;

class Actuator final : public FeedthroughParticipant<hil::ActuatorCommand, hil::ActuatorOutput> {
 public:
  explicit Actuator(const Scenario& scenario)
      : chain_(make_actuator(scenario)),
        command_link_(scenario.run.command_delay_steps),
        output_link_(scenario.run.output_delay_steps),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9),
        safe_state_(scenario.safe_state) {}

  std::string invalid(const hil::ActuatorCommand& command) const override {
    return std::isfinite(command.u_rad()) ? "" : "u_rad is not finite";
  }

  Outputs step(std::uint64_t k, const hil::ActuatorCommand& command) override {
    const double u = command.u_rad();
    const double delta = chain_.step(command_link_.pass(u), step_time_s(k, dt_ns_), dt_s_);
    hil::ActuatorOutput output;
    output.delta_rad(output_link_.pass(delta));
    output.u_rad(u);
    output.status(chain_.status());
    last_delta_rad_ = output.delta_rad();
    last_u_rad_ = u;
    return {output};
  }

  // The neutral elevator (the default) or the last delta held (scenario [safe_state]).
  std::optional<SafeState<hil::ActuatorOutput>> safe_state() override {
    hil::ActuatorOutput output;
    output.delta_rad(safe_state_.hold_last ? last_delta_rad_ : safe_state_.neutral_rad);
    output.u_rad(last_u_rad_);
    return SafeState<hil::ActuatorOutput>{output,
                                          safe_state_.hold_last ? "last delta held" : "neutral"};
  }

 private:
  hil::actuator::Chain chain_;
  DelayLine command_link_, output_link_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  const SafeStateSettings safe_state_;
  double last_delta_rad_ = 0.0;
  double last_u_rad_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  return run_participant_main<Actuator>(
      argc, argv, "hil-actuator: the actuator emulator as a lockstep participant",
      [](const Scenario& scenario) { return std::make_unique<Actuator>(scenario); });
}
