// hil-plant: the aircraft (plant core, eq. 1) as a lockstep participant (docs/lockstep.md).
// Publishes PlantState k = x(t_k); on ActuatorOutput k integrates eq. (1) over [t_k, t_k + dt] with
// delta_k held, publishes PlantState k+1 and acknowledges step k.
#include <cmath>
#include <mutex>

#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/node.hpp"
#include "hil/sim/in_process_runner.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;

class PlantNode {
 public:
  PlantNode(NodeRuntime& runtime, const Scenario& scenario)
      : rt_(runtime),
        plant_(make_plant(scenario)),
        d_w_(scenario.d_w),
        d_n_(scenario.d_n),
        dt_ns_(scenario.dt_ns()),
        dt_s_(static_cast<double>(dt_ns_) * 1e-9),
        steps_(scenario.steps()) {
    auto& p = rt_.participant();
    state_writer_ = p.make_writer<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState,
                                                                              hdds::per_step_qos());
    output_reader_ = p.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        topics::kActuatorOutput, hdds::per_step_qos(),
        [this](const hil::ActuatorOutput& output, const hdds::SampleInfo& info) {
          on_output(output, info);
        });
    // Only the start (tick 0) matters to the plant: later states follow its own integration.
    rt_.subscribe_ticks([this](const hil::ClockTick& tick) { on_tick(tick); }, false);
  }

  // Readers of PlantState in this run: the controller, and the recorder if it is in the barrier.
  bool wait_for_peers(std::chrono::milliseconds timeout) {
    std::size_t readers = 1;
    for (const auto& name : rt_.run_config().required()) {
      if (name.to_string() == names::kRecorder) ++readers;
    }
    return rt_.wait_until(
        [&] {
          return state_writer_.matched_count() >= readers && output_reader_.matched_count() >= 1;
        },
        timeout);
  }

 private:
  void publish_state(std::uint64_t step) {
    const hil::plant::State& x = plant_.state();
    const double t_s = hil::sim::step_time_s(step, dt_ns_);
    hil::PlantState s;
    s.stamp().run_id(rt_.run_id());
    s.stamp().step(step);
    s.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
    s.gamma_rad(x.gamma_rad);
    s.theta_rad(x.theta_rad);
    s.q_radps(x.q_radps);
    s.alpha_rad(x.theta_rad - x.gamma_rad);
    s.d_w_radps(d_w_.value(t_s));
    s.d_n_radps2(d_n_.value(t_s));
    state_writer_.write(s);
  }

  void on_tick(const hil::ClockTick& tick) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (tick.stamp().step() == 0 && !published_initial_) {
      published_initial_ = true;
      publish_state(0);
    }
  }

  void on_output(const hil::ActuatorOutput& output, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!rt_.accept_stamp(output.stamp(), topics::kActuatorOutput, info, next_step_)) return;
    if (!std::isfinite(output.delta_rad()) || std::fabs(output.delta_rad()) > kMaxDeflectionRad) {
      rt_.reject(
          topics::kActuatorOutput, info,
          "delta_rad " + std::to_string(output.delta_rad()) + " is not finite or beyond 90 deg");
      return;
    }
    const auto start = monotonic_ns();
    const std::uint64_t k = next_step_++;
    plant_.step(hil::sim::step_time_s(k, dt_ns_), dt_s_, output.delta_rad());
    if (k + 1 < steps_) {
      if (hil::sim::plant_state_runaway(plant_.state())) {
        rt_.fail("diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k + 1));
        return;
      }
      publish_state(k + 1);  // data in flight: nobody uses it before tick k+1
    }
    rt_.ack(k, monotonic_ns() - start);
  }

  static constexpr double kMaxDeflectionRad = 3.14159265358979323846 / 2.0;

  NodeRuntime& rt_;
  hil::plant::LongitudinalPlant plant_;
  const hil::plant::Disturbance d_w_, d_n_;
  const std::int64_t dt_ns_;
  const double dt_s_;
  const std::uint64_t steps_;
  hdds::Writer<hil::PlantState, hil::PlantStatePubSubType> state_writer_;
  hdds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_reader_;
  std::mutex mutex_;
  std::uint64_t next_step_ = 0;
  bool published_initial_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  return run_node_main(
      argc, argv, names::kPlant, "hil-plant: the aircraft plant as a lockstep participant",
      [](NodeRuntime& rt, const Scenario& scenario) {
        auto node = std::make_unique<PlantNode>(rt, scenario);
        if (!node->wait_for_peers(std::chrono::seconds(10))) {
          throw std::runtime_error("peers did not match within 10 s (controller on " +
                                   std::string(topics::kPlantState) + ", actuator on " +
                                   std::string(topics::kActuatorOutput) + ")");
        }
        return std::shared_ptr<void>(std::move(node));
      });
}
