// The in-process runner: plant, actuator and controller cores stepped in one process with exactly
// the per-step schedule of the distributed run (docs/lockstep.md "One step"). It is the reference
// every distributed run of a scenario must equal bit for bit.
//
// Step k (t_k = k * dt, computed from integer nanoseconds):
//   1. the plant reports x(t_k)                                          (PlantState k)
//   2. the controller computes u_k from x(t_k) and gamma_d(t_k)           (ActuatorCommand k)
//   3. the actuator computes delta_k from u_{k - command_delay}           (ActuatorOutput k)
//   4. the plant integrates eq. (1) over [t_k, t_k + dt] holding delta_{k - output_delay}
// Samples before step 0 of a delayed link are 0.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::sim {

struct RunOutcome {
  std::uint64_t steps_completed = 0;
  bool complete = false;
  std::string end_reason;  // "completed", "diverged: ...", "interrupted"
  // With a [cargo] extraction: when the cargo left over the ramp (end of that plant step), s.
  std::optional<double> cargo_exit_time_s;
};

// Runs the scenario; calls `on_step` once per completed step, in order. `should_stop` is polled
// every step (an interrupt). A non-finite or runaway plant state (|gamma| or |theta| > 90 deg,
// plant::state_runaway, the plant nodes' test too) ends the run with complete = false and the
// reason. t_k and the link delays are hil/common/step.hpp's, which the nodes use.
RunOutcome run_in_process(const common::Scenario& scenario,
                          const std::function<void(const common::StepRecord&)>& on_step,
                          const std::function<bool()>& should_stop = {});

}  // namespace hil::sim
