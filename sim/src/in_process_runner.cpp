#include "hil/sim/in_process_runner.hpp"

#include "hil/common/step.hpp"
#include "hil/recorder/record_fields.hpp"

namespace hil::sim {

RunOutcome run_in_process(const common::Scenario& scenario,
                          const std::function<void(const common::StepRecord&)>& on_step,
                          const std::function<bool()>& should_stop) {
  plant::LongitudinalPlant plant = common::make_plant(scenario);
  actuator::Chain actuator = common::make_actuator(scenario);
  auto controller = common::make_controller(scenario);
  common::DelayLine command_link(scenario.run.command_delay_steps);
  common::DelayLine output_link(scenario.run.output_delay_steps);
  const plant::Disturbance d_w(scenario.d_w);
  const plant::Disturbance d_n(scenario.d_n);

  const std::int64_t dt_ns = scenario.dt_ns();
  const double dt_s = static_cast<double>(dt_ns) * 1e-9;
  const std::uint64_t steps = scenario.steps();

  RunOutcome outcome;
  common::StepRecord record;
  for (std::uint64_t k = 0; k < steps; ++k) {
    if (should_stop && should_stop()) {
      outcome.end_reason = "interrupted";
      return outcome;
    }
    const double t_s = common::step_time_s(k, dt_ns);
    const plant::State x = plant.state();
    if (plant::state_runaway(x)) {
      outcome.end_reason =
          "diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k);
      return outcome;
    }

    controller::Measurement measurement{};
    measurement.t_s = t_s;
    measurement.gamma_rad = x.gamma_rad;
    measurement.theta_rad = x.theta_rad;
    measurement.q_radps = x.q_radps;
    measurement.reference = controller::reference_at(scenario.reference, t_s);
    const double u = controller->step(measurement, dt_s);
    const double delta = actuator.step(command_link.pass(u), t_s, dt_s);
    const double delta_held = output_link.pass(delta);

    // The law's and the plant's quantities by the table (record_fields.hpp, in_process "law" and
    // "plant"); the runner's own below. The same quantities the distributed recorder takes from
    // the topics (recorder/src/recorder.cpp).
    const controller::Diagnostics& diag = controller->diagnostics();
#define HIL_FROM_law(column, field) record.column = diag.field;
#define HIL_FROM_plant(column, field) record.column = x.field;
#define HIL_FROM_runner(column, field)
#define HIL_FROM_CORE(column, type, unit, topic, field, in_process, ...) \
  HIL_FROM_##in_process(column, field)
    HIL_RECORD_FIELDS(HIL_FROM_CORE)
#undef HIL_FROM_CORE
#undef HIL_FROM_runner
#undef HIL_FROM_plant
#undef HIL_FROM_law
    // The runner's own columns: one assignment each below. A new "runner" line in the table stops
    // the build here until it is set, instead of recording 0.
#define HIL_RUNNER_law 0
#define HIL_RUNNER_plant 0
#define HIL_RUNNER_runner 1
#define HIL_COUNT_RUNNER(column, type, unit, topic, field, in_process, ...) +HIL_RUNNER_##in_process
    static_assert(0 HIL_RECORD_FIELDS(HIL_COUNT_RUNNER) == 9,
                  "record_fields.hpp has a column the runner computes that is not set here");
#undef HIL_COUNT_RUNNER
#undef HIL_RUNNER_runner
#undef HIL_RUNNER_plant
#undef HIL_RUNNER_law
    record.step = k;
    record.t_s = t_s;
    record.gamma_d_rad = measurement.reference.gamma_d_rad;
    record.alpha_rad = x.theta_rad - x.gamma_rad;
    record.u_rad = u;
    record.delta_rad = delta_held;
    record.d_w_radps = d_w.value(t_s);
    record.d_n_radps2 = d_n.value(t_s);
    record.actuator_status = actuator.status();

    plant.step(t_s, dt_s, delta_held);
    outcome.cargo_exit_time_s = plant.cargo_exit_time_s();
    on_step(record);
    outcome.steps_completed = k + 1;
  }
  outcome.complete = true;
  outcome.end_reason = "completed";
  return outcome;
}

}  // namespace hil::sim
