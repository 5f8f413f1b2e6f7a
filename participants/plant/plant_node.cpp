// hil-plant: the aircraft (plant core, eq. 1) as a participant of a distributed run
// (docs/lockstep.md, docs/realtime.md). A stateful participant: its output of step k is the state
// x(t_k), and its update integrates eq. (1) over [t_k, t_k + dt] with delta_k held. When it runs
// (state 0 on tick 0 and state k+1 after delta_k in the barrier; on tick k with a free-running
// actuator's latest delta; on its own wall clock as a free-running rig, with the mock-rig faults
// of --mock-*), the stamps, the acks, the loop's latency and the actuator's safe state are the
// participant host's (hil/framework/participant_host.hpp).
#include <cmath>

#include "hil/framework/participant_host.hpp"

namespace {

using namespace hil::common;

class Plant final : public StatefulParticipant<hil::ActuatorOutput, hil::PlantState> {
 public:
  explicit Plant(const Scenario& scenario)
      : plant_(make_plant(scenario)),
        d_w_(scenario.d_w),
        d_n_(scenario.d_n),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9) {}

  std::string invalid(const hil::ActuatorOutput& output) const override {
    if (!std::isfinite(output.delta_rad()) || std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
      return "delta_rad " + std::to_string(output.delta_rad()) + " is not finite or beyond 90 deg";
    }
    return "";
  }

  hil::PlantState output(std::uint64_t k) override {
    hil::PlantState s;  // its fields from the one table (hil/scenario/plant_state_fields.hpp)
    set_plant_state_fields(s,
                           plant_state_values(plant_.state(), d_w_, d_n_, step_time_s(k, dt_ns_)));
    return s;
  }

  // Eq. (1) over [t_k, t_k + dt]; the run fails if the state ran away.
  void update(std::uint64_t k, const hil::ActuatorOutput& output) override {
    plant_.step(step_time_s(k, dt_ns_), dt_s_, output.delta_rad());
    if (hil::plant::state_runaway(plant_.state())) {
      throw StepFailed("diverged: plant state left |angle| <= 90 deg at step " +
                       std::to_string(k + 1));
    }
  }

 private:
  static constexpr double kMaxDeflectionRad = 3.14159265358979323846 / 2.0;

  hil::plant::LongitudinalPlant plant_;
  const hil::plant::Disturbance d_w_, d_n_;
  const std::int64_t dt_ns_;
  const double dt_s_;
};

}  // namespace

int main(int argc, char** argv) {
  return run_participant_main<Plant>(
      argc, argv, "hil-plant: the aircraft plant as a lockstep participant",
      [](const Scenario& scenario) { return std::make_unique<Plant>(scenario); });
}
