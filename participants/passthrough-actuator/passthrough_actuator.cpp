// hil-actuator-passthrough: an ideal actuator, delta_k = u_k, as a participant of a run: the
// smallest participant kind, the example of docs/architecture.md "Adding a participant". It
// declares its input (ActuatorCommand) and output (ActuatorOutput) and computes; the host does the
// rest (stamps, acks, step modes, watchdogs, peer checks). Its safe state is the scenario's neutral
// elevator (safe_state.neutral_deg).
// In place of hil-actuator it equals hil-sim of a scenario whose [actuator] chain is [].
#include <cmath>

#include "hil/framework/participant_host.hpp"

namespace {

using namespace hil::common;

class PassThrough final : public FeedthroughParticipant<hil::ActuatorCommand, hil::ActuatorOutput> {
 public:
  explicit PassThrough(double neutral_rad) : neutral_rad_(neutral_rad) {}

  std::string invalid(const hil::ActuatorCommand& command) const override {
    return std::isfinite(command.u_rad()) ? "" : "u_rad is not finite";
  }

  Outputs step(std::uint64_t /*k*/, const hil::ActuatorCommand& command) override {
    hil::ActuatorOutput output;
    output.delta_rad(command.u_rad());
    output.u_rad(command.u_rad());
    return {output};
  }

  std::optional<SafeState<hil::ActuatorOutput>> safe_state() override {
    hil::ActuatorOutput neutral;
    neutral.delta_rad(neutral_rad_);
    return SafeState<hil::ActuatorOutput>{neutral, "neutral"};
  }

 private:
  const double neutral_rad_;
};

}  // namespace

int main(int argc, char** argv) {
  return run_participant_main<PassThrough>(
      argc, argv, "hil-actuator-passthrough: an ideal actuator (delta = u) as a participant",
      [](const Scenario& scenario) {
        return std::make_unique<PassThrough>(scenario.safe_state.neutral_rad);
      });
}
