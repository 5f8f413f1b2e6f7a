// hil-actuator: the actuator-nonlinearity emulator (actuator core) as a participant of a
// distributed run (docs/lockstep.md, docs/realtime.md). On ActuatorCommand k: delta_k = chain(u_{k
// - command_delay}); publishes ActuatorOutput k with delta_{k - output_delay}, the value the plant
// holds over step k; acks k. With a free-running controller (a rig): on tick k, from the latest
// command, whose age is measured. Free-running itself: its own loop at dt on its own wall clock,
// from the latest command, stamping its own samples.
#include <cmath>
#include <cstdlib>
#include <mutex>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/common/node.hpp"
#include "hil/common/step.hpp"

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
        rig_(runtime.free_running(names::kActuator)),
        rig_controller_(runtime.free_running(names::kController)),
        safe_state_(scenario.safe_state) {
    auto& p = rt_.participant();
    output_writer_ = p.make_writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        topics::kActuatorOutput, rt_.data_qos());
    command_reader_ = p.make_reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        topics::kActuatorCommand, rt_.data_qos(),
        [this](const hil::ActuatorCommand& command, const hdds::SampleInfo& info) {
          on_command(command, info);
        });
    if (rig_controller_) {
      rt_.subscribe_ticks([this](const hil::ClockTick& tick) { on_tick(tick); });
    }
    if (rig_ || rig_controller_) {
      rt_.watch_latest_input(topics::kActuatorCommand, names::kController,
                             scenario.watchdog.command_max_age_periods,
                             scenario.watchdog.rig_silence_s);
    }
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
      if (command_reader_.matched_count() < 1) {
        missing += (missing.empty() ? "" : ", ") + std::string("controller writing ") +
                   topics::kActuatorCommand;
      }
      return missing;
    });
    rt_.set_end_hook([this] { go_safe(); });
    if (rig_) rt_.start_free_running([this](std::uint64_t n) { free_running_period(n); });
  }

  // The end of the run, however it ended: one last ActuatorOutput with the safe command (the last
  // delta held, or the neutral elevator) and status kSafeState, stamped the step after the last
  // one computed, delivered (bounded) before the participant goes. A rig in the plant role applies
  // it; the plant node and the recorders ignore it.
  void go_safe() {
    hil::ActuatorOutput output;
    {
      std::lock_guard<std::mutex> lock(mutex_);  // mutex_ before safe_mutex_, as in compute()
      std::lock_guard<std::mutex> last(safe_mutex_);
      const std::uint64_t step = rig_ ? last_rig_step_ + 1 : next_step_;
      output.stamp().run_id(rt_.run_id());
      output.stamp().step(step);
      output.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
      output.delta_rad(safe_state_.hold_last ? last_delta_rad_ : safe_state_.neutral_rad);
      output.u_rad(last_u_rad_);
      output.status(hil::actuator::kSafeState);
    }
    output_writer_.write(output);
    const bool delivered = output_writer_.wait_for_acknowledgments(std::chrono::milliseconds(300));
    rt_.log().info("safe state: delta {:.6g} deg ({}) sent as step {}{}",
                   output.delta_rad() * 180.0 / 3.14159265358979323846,
                   safe_state_.hold_last ? "last delta held" : "neutral", output.stamp().step(),
                   delivered ? "" : " (not acknowledged within 300 ms)");
    rt_.log().flush();  // the teardown that follows can crash inside Fast DDS after a peer died
  }

 private:
  void on_command(const hil::ActuatorCommand& command, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (rig_ || rig_controller_) {
      // The latest sample counts, whichever step it names.
      const auto last = have_command_ ? std::optional<std::uint64_t>(command_step_) : std::nullopt;
      if (!rt_.accept_rig_stamp(command.stamp(), topics::kActuatorCommand, info, last)) return;
    } else if (!rt_.accept_stamp(command.stamp(), topics::kActuatorCommand, info, next_step_)) {
      return;
    }
    if (!std::isfinite(command.u_rad())) {
      rt_.reject(topics::kActuatorCommand, info, "u_rad is not finite");
      return;
    }
    if (!rt_.accept_writer(topics::kActuatorCommand, info)) return;
    if (rig_ || rig_controller_) {
      latest_u_ = command.u_rad();
      command_step_ = command.stamp().step();
      command_arrival_ns_ = monotonic_ns();
      rt_.latest_input_arrived(command_arrival_ns_);
      have_command_ = true;
      if (rig_controller_) compute_due_steps();
      return;
    }
    const auto start = monotonic_ns();
    const std::uint64_t k = next_step_++;
    compute(k, command.u_rad());
    rt_.ack(k, monotonic_ns() - start);
  }

  void on_tick(const hil::ClockTick& tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_tick_ || tick.stamp().step() > latest_tick_) latest_tick_ = tick.stamp().step();
    have_tick_ = true;
    compute_due_steps();
  }

  // A free-running controller: delta_k on tick k from the latest command (none yet: it waits).
  void compute_due_steps() {
    while (have_command_ && have_tick_ && latest_tick_ >= next_step_) {
      const auto start = monotonic_ns();
      rt_.latest_input_used(command_arrival_ns_, start);
      const std::uint64_t k = next_step_++;
      compute(k, latest_u_);
      rt_.ack(k, monotonic_ns() - start);
    }
  }

  // A free-running actuator: period n of its own clock from the latest command.
  // The lock covers only the copy of the input, never a DDS write (see the controller's).
  void free_running_period(std::uint64_t n) {
    double u_rad;
    std::int64_t arrival_ns;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!have_command_) return;  // no command yet: no output
      u_rad = latest_u_;
      arrival_ns = command_arrival_ns_;
    }
    rt_.latest_input_used(arrival_ns, monotonic_ns());
    compute(n, u_rad);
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
  hdds::Reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> command_reader_;
  const bool rig_, rig_controller_;
  const SafeStateSettings safe_state_;
  // The last output, for the safe state (compute() runs under mutex_ or on the rig thread).
  std::mutex safe_mutex_;
  double last_delta_rad_ = 0.0;
  double last_u_rad_ = 0.0;
  std::uint64_t last_rig_step_ = 0;
  std::mutex mutex_;
  std::uint64_t next_step_ = 0;
  // Latest-sample input (a free-running controller, or this actuator free-running).
  double latest_u_ = 0.0;
  std::uint64_t command_step_ = 0;
  std::int64_t command_arrival_ns_ = 0;
  bool have_command_ = false;
  std::uint64_t latest_tick_ = 0;
  bool have_tick_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(argc, argv, names::kActuator,
                       "hil-actuator: the actuator emulator as a lockstep participant",
                       [](NodeRuntime& rt, const Scenario& scenario) {
                         return std::shared_ptr<void>(std::make_shared<ActuatorNode>(rt, scenario));
                       });
}
