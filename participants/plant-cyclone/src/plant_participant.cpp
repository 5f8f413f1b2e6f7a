// The plant on Cyclone DDS: the Cyclone binding of the plant participant. The step protocol is
// hil_protocol's (hil/common/protocol/: the input's schedule and its stamp checks, the ack rule,
// the clock watchdog) and hil_process's (the lifecycle, who may write what, the rejections), the
// same code the Fast DDS participants run; the plant is the plant core, its disturbances and the
// PlantState table (hil/scenario/plant_state_fields.hpp), as in hil-plant and hil-sim. What is
// here is Cyclone's: the PlantState writer and ActuatorOutput reader, their C samples, and the
// peer check on them; the runtime around it is runtime.hpp.
#include "hil/cyclone/plant_participant.hpp"

#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "hil/actuator/stages.hpp"
#include "hil/common/names.hpp"
#include "hil/common/protocol/step_schedule.hpp"
#include "hil/common/step.hpp"
#include "hil/cyclone/runtime.hpp"
#include "hil/scenario/plant_state_fields.hpp"
#include "hil/scenario/scenario.hpp"
#include "hil_c/ActuatorOutput.h"
#include "hil_c/PlantState.h"

namespace hil::cyclone {
namespace {

using common::LifecycleEvent;
namespace names = common::names;
namespace topics = common::topics;
namespace protocol = common::protocol;

constexpr double kMaxDeflectionRad = 3.14159265358979323846 / 2.0;

// The table covers every field of the C type after its stamp: a field added to the IDL and not to
// HIL_PLANT_STATE_FIELDS does not build.
static_assert(sizeof(hil_PlantState) ==
                  sizeof(hil_StepStamp) + common::kPlantStateFieldCount * sizeof(double),
              "hil_PlantState has a field that HIL_PLANT_STATE_FIELDS does not list");

class Plant {
 public:
  Plant(const PlantOptions& options, std::shared_ptr<spdlog::logger> log)
      : options_(options), rt_(names::kPlant, options, std::move(log)) {}

  int run() {
    int status = kExitFailure;
    const auto& log = rt_.log();
    try {
      rt_.watch_role(names::kActuator);
      rt_.start();
      const common::Scenario& scenario = rt_.accept_run_config();
      make_schedule();
      make_plant_endpoints(scenario);
      if (!wait_for_peers()) {
        if (rt_.ended()) {
          status = rt_.exit_code();
        } else {
          throw std::runtime_error("peers did not match within " +
                                   std::to_string(options_.match_timeout.count() / 1000) +
                                   " s (controller on " + std::string(topics::kPlantState) +
                                   ", actuator on " + std::string(topics::kActuatorOutput) + ")");
        }
      } else {
        rt_.apply(LifecycleEvent::kPeersMatched);
        if (rt_.phase() == common::LifecyclePhase::kReady) log->info("ready");
        status = rt_.wait_for_end();
      }
    } catch (const common::ScenarioError& e) {
      log->error("{}", e.what());
      if (rt_.has_status_writer()) rt_.apply(LifecycleEvent::kFailed, e.what());
      status = kExitUsage;
    } catch (const RunRefused& e) {
      log->error("{}", e.what());
      status = kExitUsage;
    } catch (const std::exception& e) {
      log->error("{}", e.what());
      if (rt_.has_status_writer()) rt_.apply(LifecycleEvent::kFailed, e.what());
      status = shutdown_requested() ? kExitInterrupted : kExitFailure;
    }
    rt_.publish_final_status();
    return status;
  }

 private:
  // The input's schedule (protocol::step_mode of the run): this plant steps on the actuator's
  // outputs in the barrier (kOnInput), whatever the clock mode; a run that makes it or the
  // actuator a free-running rig is refused (it has no own clock and no latest-sample input).
  void make_schedule() {
    const RunConfigCopy& config = rt_.config();
    const protocol::StepMode mode = protocol::step_mode(
        [&config](const std::string& who) { return listed(config.free_running, who); },
        names::kPlant, names::kActuator, /*joins_ticks=*/false);
    if (mode != protocol::StepMode::kOnInput) {
      rt_.refuse("refusing run " + std::to_string(config.run_id) +
                 ": hil-plant-cyclone steps only in the barrier, on each actuator output, and "
                 "this run needs the schedule '" +
                 protocol::to_string(mode) + "' (a free-running " +
                 (mode == protocol::StepMode::kOwnClock ? "plant" : "actuator") +
                 "): use hil-plant");
    }
    protocol::ScheduleSettings settings;
    settings.mode = mode;
    settings.run_id = config.run_id;
    settings.dt_ns = config.dt_ns;
    settings.steps = config.steps;
    schedule_.emplace(settings);
  }

  // The same core, disturbances and table as hil-plant.
  void make_plant_endpoints(const common::Scenario& scenario) {
    plant_.emplace(common::make_plant(scenario));
    d_w_.emplace(scenario.d_w);
    d_n_.emplace(scenario.d_n);
    dt_ns_ = rt_.config().dt_ns;
    dt_s_ = static_cast<double>(dt_ns_) * 1e-9;
    steps_ = rt_.config().steps;
    state_readers_ = listed(rt_.config().required, names::kRecorder) ? 2 : 1;
    state_writer_ = rt_.domain().writer(hil_PlantState_desc, topics::kPlantState, per_step_qos());
    output_reader_ =
        rt_.domain().reader(hil_ActuatorOutput_desc, topics::kActuatorOutput, per_step_qos());
    rt_.attach(output_reader_, [this] {
      take_each<hil_ActuatorOutput>(
          output_reader_, [this](const hil_ActuatorOutput& output, const dds_sample_info_t& info) {
            on_output(output, info);
          });
    });
    rt_.on_tick_step([this](std::uint64_t step) {
      if (step == 0 && !published_initial_) {
        published_initial_ = true;
        publish_state(0);  // state 0 needs no input
      }
    });
  }

  bool wait_for_peers() {
    return rt_.wait_until(
        [this] {
          // The controller (and the recorder if it is in the barrier) read the state, and the
          // actuator of this run, known from its status, is pinned (docs/topics.md).
          return matched_readers(state_writer_) >= state_readers_ &&
                 matched_writers(output_reader_) >= 1 && rt_.pin_role(names::kActuator);
        },
        options_.match_timeout);
  }

  void publish_state(std::uint64_t step) {
    hil_PlantState s;
    std::memset(&s, 0, sizeof s);
    s.stamp.run_id = rt_.run_id();
    s.stamp.step = step;
    s.stamp.t_ns = static_cast<std::int64_t>(step) * dt_ns_;
    common::assign_plant_state_fields(
        s, common::plant_state_values(plant_->state(), *d_w_, *d_n_,
                                      common::step_time_s(step, dt_ns_)));
    const dds_return_t rc = dds_write(state_writer_, &s);
    if (rc < 0)
      rt_.fail("PlantState " + std::to_string(step) + ": write failed: " + dds_strretcode(rc));
  }

  // hil/actuator/output: the writer, the stamp (the schedule's check), the value, then every step
  // the schedule allows.
  void on_output(const hil_ActuatorOutput& output, const dds_sample_info_t& info) {
    if (rt_.ended()) return;
    if (!rt_.accept_writer(topics::kActuatorOutput, output_reader_, info)) return;
    // The actuator's safe command at the end of the run (ActuatorOutput.idl): not a step's
    // output; this plant steps only in the barrier, so it has nothing to hold.
    if ((output.status & actuator::kSafeState) != 0u) return;
    const protocol::Stamp stamp{output.stamp.run_id, output.stamp.step, output.stamp.t_ns};
    if (!rt_.judge_stamp(schedule_->check(stamp), topics::kActuatorOutput, output_reader_, info))
      return;
    if (!std::isfinite(output.delta_rad) || std::fabs(output.delta_rad) > kMaxDeflectionRad) {
      rt_.reject(
          topics::kActuatorOutput, output_reader_, info, common::RejectReason::kValue,
          "delta_rad " + std::to_string(output.delta_rad) + " is not finite or beyond 90 deg");
      return;
    }
    schedule_->accept(output, stamp.step, 0);
    schedule_->run_ready(
        [this](std::uint64_t k, const hil_ActuatorOutput& input, std::int64_t) { step(k, input); });
  }

  // Eq. (1) over [t_k, t_k + dt] with delta_k held, state k+1 out (unless k is the last step; a
  // runaway state fails the run), the ack of k.
  void step(std::uint64_t k, const hil_ActuatorOutput& input) {
    const std::int64_t start = monotonic_ns();
    plant_->step(common::step_time_s(k, dt_ns_), dt_s_, input.delta_rad);
    if (k + 1 < steps_) {
      if (plant::state_runaway(plant_->state())) {
        schedule_->stop();
        rt_.fail("diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k + 1));
        return;
      }
      publish_state(k + 1);  // data in flight: nobody uses it before tick k+1
    }
    rt_.ack(k, monotonic_ns() - start);
  }

  const PlantOptions options_;
  Runtime rt_;
  std::optional<protocol::StepSchedule<hil_ActuatorOutput>> schedule_;
  dds_entity_t state_writer_ = 0, output_reader_ = 0;
  std::uint32_t state_readers_ = 1;
  std::optional<plant::LongitudinalPlant> plant_;
  std::optional<plant::Disturbance> d_w_, d_n_;
  std::int64_t dt_ns_ = 0;
  double dt_s_ = 0;
  std::uint64_t steps_ = 0;
  bool published_initial_ = false;
};

}  // namespace

int run_plant(const PlantOptions& options, std::shared_ptr<spdlog::logger> log) {
  int status = kExitFailure;
  {
    Plant plant(options, std::move(log));
    status = plant.run();
    exit_if_teardown_hangs(status);  // bounds the deletion of the DDS entities below
  }
  return status;
}

}  // namespace hil::cyclone
