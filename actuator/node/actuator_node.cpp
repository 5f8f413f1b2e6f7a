// hil-actuator: the actuator-nonlinearity emulator (actuator core) as a lockstep participant
// (docs/lockstep.md). On ActuatorCommand k: delta_k = chain(u_{k - command_delay}); publishes
// ActuatorOutput k with delta_{k - output_delay}, the value the plant holds over step k; acks k.
#include <cmath>
#include <mutex>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/common/node.hpp"
#include "hil/sim/delay_line.hpp"
#include "hil/sim/in_process_runner.hpp"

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
        dt_s_(static_cast<double>(dt_ns_) * 1e-9) {
    auto& p = rt_.participant();
    output_writer_ = p.make_writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        topics::kActuatorOutput, hdds::per_step_qos());
    command_reader_ = p.make_reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        topics::kActuatorCommand, hdds::per_step_qos(),
        [this](const hil::ActuatorCommand& command, const hdds::SampleInfo& info) {
          on_command(command, info);
        });
  }

  bool wait_for_peers(std::chrono::milliseconds timeout) {
    std::size_t readers = 1;  // the plant, and the recorder if it is in the barrier
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) ++readers;
    }
    return rt_.wait_until(
        [&] {
          return output_writer_.matched_count() >= readers && command_reader_.matched_count() >= 1;
        },
        timeout);
  }

 private:
  void on_command(const hil::ActuatorCommand& command, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!rt_.accept_stamp(command.stamp(), topics::kActuatorCommand, info, next_step_)) return;
    if (!std::isfinite(command.u_rad())) {
      rt_.reject(topics::kActuatorCommand, info, "u_rad is not finite");
      return;
    }
    const auto start = monotonic_ns();
    const std::uint64_t k = next_step_++;
    const double delta =
        chain_.step(command_link_.pass(command.u_rad()), hil::sim::step_time_s(k, dt_ns_), dt_s_);
    hil::ActuatorOutput output;
    output.stamp(command.stamp());
    output.delta_rad(output_link_.pass(delta));
    output.u_rad(command.u_rad());
    output.status(chain_.status());
    output_writer_.write(output);
    rt_.ack(k, monotonic_ns() - start);
  }

  NodeRuntime& rt_;
  hil::actuator::Chain chain_;
  hil::sim::DelayLine command_link_, output_link_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  hdds::Writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_writer_;
  hdds::Reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> command_reader_;
  std::mutex mutex_;
  std::uint64_t next_step_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(
      argc, argv, names::kActuator, "hil-actuator: the actuator emulator as a lockstep participant",
      [](NodeRuntime& rt, const Scenario& scenario) {
        auto node = std::make_unique<ActuatorNode>(rt, scenario);
        if (!node->wait_for_peers(std::chrono::seconds(10))) {
          throw std::runtime_error("peers did not match within 10 s (controller on " +
                                   std::string(topics::kActuatorCommand) + ", plant on " +
                                   std::string(topics::kActuatorOutput) + ")");
        }
        return std::shared_ptr<void>(std::move(node));
      });
}
