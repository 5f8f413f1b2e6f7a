// hil-actuator: the actuator-nonlinearity emulator (actuator core) as a participant of a
// distributed run (docs/lockstep.md, docs/realtime.md). Its step k: delta_k = chain(u_{k -
// command_delay}) from ActuatorCommand k; publishes ActuatorOutput k with delta_{k - output_delay},
// the value the plant holds over step k; acks k. When step k runs is the shared schedule's
// (StepInput, docs/lockstep.md "The node interface"): on ActuatorCommand k in the barrier; on tick
// k from the latest command with a free-running controller; on its own clock when it is the rig.
// However the run ends, it sends its safe state last.
#include <cmath>
#include <cstdlib>
#include <mutex>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/common/step.hpp"
#include "hil/framework/node.hpp"
#include "hil/framework/step_input.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;

class ActuatorNode {
 public:
  ActuatorNode(NodeRuntime& runtime, const Scenario& scenario)
      : rt_(runtime),
        chain_(make_actuator(scenario)),
        command_link_(scenario.run.command_delay_steps),
        output_link_(scenario.run.output_delay_steps),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9),
        input_(runtime, input_spec(scenario)),
        rig_(input_.mode() == StepMode::kOwnClock),
        safe_state_(scenario.safe_state) {
    output_writer_ =
        rt_.participant().make_writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
            topics::kActuatorOutput, rt_.data_qos());
    input_.start();
    std::size_t readers = 1;  // the plant, and the recorder if it is in the barrier
    // Reliable readers only: a best-effort observer (hil-monitor) matching first must not make
    // this node READY before a consumer of the run is matched (it would lose step 0).
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) ++readers;
    }
    rt_.set_peer_check([this, readers]() -> std::string {
      std::string missing;
      if (const std::size_t n = output_writer_.matched_reliable_count(); n < readers) {
        missing = std::string(readers > 1 ? "plant and recorder" : "plant") + " reading " +
                  topics::kActuatorOutput + " (" + std::to_string(n) + " of " +
                  std::to_string(readers) + " reliable readers)";
      }
      if (input_.matched_writers() < 1) {
        missing += (missing.empty() ? "" : ", ") + std::string("controller writing ") +
                   topics::kActuatorCommand;
      }
      return missing;
    });
    rt_.set_end_hook([this] { go_safe(); });
  }

  // The end of the run, however it ended: one last ActuatorOutput with the safe command (the last
  // delta held, or the neutral elevator) and status kSafeState, stamped the step after the last
  // one computed, delivered (bounded) before the participant goes. A rig in the plant role applies
  // it; the plant node and the recorders ignore it.
  void go_safe() {
    hil::ActuatorOutput output;
    // No step runs meanwhile; the schedule's lock before safe_mutex_, as in a step.
    input_.exclusive([&](std::uint64_t next_step) {
      std::lock_guard<std::mutex> last(safe_mutex_);
      const std::uint64_t step = rig_ ? last_rig_step_ + 1 : next_step;
      output.stamp().run_id(rt_.run_id());
      output.stamp().step(step);
      output.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
      output.delta_rad(safe_state_.hold_last ? last_delta_rad_ : safe_state_.neutral_rad);
      output.u_rad(last_u_rad_);
      output.status(hil::actuator::kSafeState);
    });
    output_writer_.write(output);
    const bool delivered = output_writer_.wait_for_acknowledgments(std::chrono::milliseconds(300));
    rt_.log().info("safe state: delta {:.6g} deg ({}) sent as step {}{}",
                   output.delta_rad() * 180.0 / 3.14159265358979323846,
                   safe_state_.hold_last ? "last delta held" : "neutral", output.stamp().step(),
                   delivered ? "" : " (not acknowledged within 300 ms)");
    rt_.log().flush();  // the teardown that follows can crash inside Fast DDS after a peer died
  }

 private:
  // The input: ActuatorCommand. In the barrier command k is the grant of step k (the controller
  // computed it once granted), so no tick is read.
  StepInputSpec<hil::ActuatorCommand> input_spec(const Scenario& scenario) {
    StepInputSpec<hil::ActuatorCommand> spec;
    spec.topic = topics::kActuatorCommand;
    spec.producer = names::kController;
    spec.max_age_periods = scenario.watchdog.command_max_age_periods;
    spec.silence_s = scenario.watchdog.rig_silence_s;
    spec.invalid = [](const hil::ActuatorCommand& command) -> std::string {
      return std::isfinite(command.u_rad()) ? "" : "u_rad is not finite";
    };
    spec.update = [this](std::uint64_t k, const hil::ActuatorCommand& command) {
      const auto start = monotonic_ns();
      compute(k, command.u_rad());
      if (!rig_) rt_.ack(k, monotonic_ns() - start);
    };
    return spec;
  }

  // delta of step k (stamped k, t_k = k dt) from the command u; publishes ActuatorOutput k.
  void compute(std::uint64_t k, double u_rad) {
    const double delta = chain_.step(command_link_.pass(u_rad), step_time_s(k, dt_ns_), dt_s_);
    hil::ActuatorOutput output;
    output.stamp().run_id(rt_.run_id());
    output.stamp().step(k);
    output.stamp().t_ns(static_cast<std::int64_t>(k) * dt_ns_);
    output.delta_rad(output_link_.pass(delta));
    output.u_rad(u_rad);
    output.status(chain_.status());
    {
      std::lock_guard<std::mutex> lock(safe_mutex_);
      last_delta_rad_ = output.delta_rad();
      last_u_rad_ = u_rad;
      last_rig_step_ = k;
    }
    output_writer_.write(output);
  }

  NodeRuntime& rt_;
  hil::actuator::Chain chain_;
  DelayLine command_link_, output_link_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  hdds::Writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_writer_;
  StepInput<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> input_;
  const bool rig_;  // this actuator is free-running: its samples are its own periods, no acks
  const SafeStateSettings safe_state_;
  // The last output, for the safe state (compute() runs under the schedule's lock or on the rig
  // thread).
  std::mutex safe_mutex_;
  double last_delta_rad_ = 0.0;
  double last_u_rad_ = 0.0;
  std::uint64_t last_rig_step_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(argc, argv, names::kActuator,
                       "hil-actuator: the actuator emulator as a lockstep participant",
                       [](NodeRuntime& rt, const Scenario& scenario) {
                         return std::shared_ptr<void>(std::make_shared<ActuatorNode>(rt, scenario));
                       });
}
