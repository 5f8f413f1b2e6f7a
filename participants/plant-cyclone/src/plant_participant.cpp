// Mirrors the lockstep participant of the Fast DDS nodes (participants/framework/src/node.cpp,
// NodeRuntime) and the plant node around it (participants/plant/plant_node.cpp): the same protocol
// (docs/lockstep.md), the same topics, checks on every sample, lifecycle and exit statuses. It
// cannot share them: NodeRuntime is built on hil_dds's Fast DDS endpoints. Everything that is not
// DDS is shared: the plant core, the scenario and its canonical text and difference (hil_scenario),
// the step time and link delay (hil_step), role and rejection bookkeeping and the lifecycle state
// names (hil_process).
#include "hil/cyclone/plant_participant.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/fmt/fmt.h>

#include <dds/version.h>

#include "hil/common/lifecycle.hpp"
#include "hil/common/names.hpp"
#include "hil/common/step.hpp"
#include "hil/common/trust.hpp"
#include "hil/cyclone/support.hpp"
#include "hil/scenario/scenario.hpp"
#include "hil_c/ActuatorOutput.h"
#include "hil_c/ClockTick.h"
#include "hil_c/ParticipantStatus.h"
#include "hil_c/PlantState.h"
#include "hil_c/RunConfig.h"
#include "hil_c/StepAck.h"

namespace hil::cyclone {
namespace {

// Participant and topic names of the testbench (docs/topics.md), spelled as the Fast DDS nodes do.
constexpr const char* kName = "plant";
constexpr const char* kClock = "clock";
constexpr const char* kRecorder = "recorder";
constexpr const char* kControl = "hil/clock/control";
constexpr const char* kAck = "hil/clock/ack";
constexpr const char* kRunConfig = "hil/run/config";
constexpr const char* kStatus = "hil/participant/status";
constexpr const char* kPlantState = "hil/plant/state";
constexpr const char* kActuatorOutput = "hil/actuator/output";
constexpr double kMaxDeflectionRad = 3.14159265358979323846 / 2.0;

// Refused configuration: exit status 2 (the status says ERROR with the reason).
class RunRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The name of a state for log lines (the table by value shared with the Fast DDS processes).
const char* state_name(hil_LifecycleState state) {
  return common::lifecycle_state_name(static_cast<long>(state));
}

class Plant {
 public:
  Plant(const PlantOptions& options, std::shared_ptr<spdlog::logger> log)
      : options_(options), log_(std::move(log)), host_(host_name()) {}

  ~Plant() {
    // Entities first (their callbacks are none: everything is polled), then the domain.
    domain_.reset();
  }

  int run() {
    int status = kExitFailure;
    try {
      start();
      const common::Scenario& scenario = accept_run_config();
      make_plant_endpoints(scenario);
      if (!wait_for_peers()) {
        if (ended_) {
          status = exit_code_;
        } else {
          throw std::runtime_error("peers did not match within " +
                                   std::to_string(options_.match_timeout.count() / 1000) +
                                   " s (controller on " + std::string(kPlantState) +
                                   ", actuator on " + std::string(kActuatorOutput) + ")");
        }
      } else {
        set_state(hil_STATE_READY);
        log_->info("ready");
        status = wait_for_end();
      }
    } catch (const common::ScenarioError& e) {
      log_->error("{}", e.what());
      if (status_writer_ > 0) set_state(hil_STATE_ERROR, e.what());
      status = kExitUsage;
    } catch (const RunRefused& e) {
      log_->error("{}", e.what());
      status = kExitUsage;
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
      if (status_writer_ > 0) set_state(hil_STATE_ERROR, e.what());
      status = shutdown_requested() ? kExitInterrupted : kExitFailure;
    }
    if (status_writer_ > 0) {
      publish_status();  // the final state
      // The final state (FINISHED, or ERROR with its reason) must reach the clock before the
      // participant goes.
      dds_wait_for_acks(status_writer_, DDS_MSECS(500));
    }
    return status;
  }

 private:
  // --- the runtime: participant, status heartbeat, run configuration, control ticks -----------

  void start() {
    log_->info("{}: domain {}, Cyclone DDS {} UDPv4 on {} only, no multicast, peers {}", kName,
               options_.domain_id, DDS_VERSION, options_.network.interface_address, peers_text());
    roles_.watch(kClock);
    roles_.watch(common::names::kActuator);
    if (const char* delay = std::getenv("HIL_FAULT_PUMP_DELAY_MS"); delay != nullptr) {
      pump_delay_ms_ = std::clamp(std::strtol(delay, nullptr, 10), 0L, 1000L);  // bounded
      log_->warn("fault hook HIL_FAULT_PUMP_DELAY_MS: {} ms away after every wake", pump_delay_ms_);
    }
    domain_ = std::make_unique<Domain>(options_.domain_id, options_.network, kName);
    log_->debug("Cyclone configuration: {}", domain_->config());
    ack_writer_ = domain_->writer(hil_StepAck_desc, kAck, per_step_qos(32));
    config_reader_ = domain_->reader(hil_RunConfig_desc, kRunConfig, durable_qos());
    status_reader_ = domain_->reader(hil_ParticipantStatus_desc, kStatus, status_qos());
    control_reader_ = domain_->reader(hil_ClockTick_desc, kControl, per_step_qos(32));
    status_writer_ = domain_->writer(hil_ParticipantStatus_desc, kStatus, status_qos());
    waitset_ = checked(dds_create_waitset(domain_->participant()), "waitset");
    config_condition_ = attach(config_reader_);
    attach(status_reader_);
    attach(control_reader_);
    set_state(hil_STATE_STARTING);  // the first status sample; the heartbeat follows
  }

  std::string peers_text() const {
    std::string out = options_.network.interface_address;
    for (const auto& p : options_.network.peers) out += " " + p;
    return out;
  }

  dds_entity_t attach(dds_entity_t reader) {
    const dds_entity_t condition =
        checked(dds_create_readcondition(reader, DDS_ANY_STATE), "read condition");
    checked(dds_waitset_attach(waitset_, condition, reader), "waitset attach");
    return condition;
  }

  // One turn of the event loop: waits (at most until the next heartbeat, at most 10 ms) for a
  // sample, then handles the status, control and actuator-output samples, the heartbeat and the
  // clock watchdog.
  void pump() {
    const std::int64_t now = monotonic_ns();
    std::int64_t wait_ns = std::min<std::int64_t>(next_heartbeat_ns_ - now, 10000000);
    if (wait_ns < 0) wait_ns = 0;
    dds_waitset_wait(waitset_, nullptr, 0, wait_ns);
    if (pump_delay_ms_ > 0) {
      // Fault hook: this thread away after every wake (a loaded machine), while samples pile up
      // in the readers' histories (qos.hpp).
      std::this_thread::sleep_for(std::chrono::milliseconds(pump_delay_ms_));
    }
    take_each<hil_ParticipantStatus>(status_reader_, [this](const hil_ParticipantStatus& s,
                                                            const dds_sample_info_t& info) {
      const auto writer = writer_of(status_reader_, info.publication_handle);
      if (!writer) return;
      const common::GuidPrefix prefix = prefix_of(*writer);
      roles_.observe(s.participant, prefix, s.pid, s.host, s.run_id,
                     s.state == hil_STATE_FINISHED || s.state == hil_STATE_ERROR, monotonic_ns());
      if (std::strcmp(s.participant, kClock) != 0) return;
      // Once the run's clock is pinned, only its heartbeat counts (docs/topics.md).
      if (!roles_.may_be(kClock, prefix)) return;
      clock_seen_ns_ = monotonic_ns();
    });
    take_each<hil_ClockTick>(
        control_reader_,
        [this](const hil_ClockTick& tick, const dds_sample_info_t& info) { on_tick(tick, info); });
    if (output_reader_ > 0) {
      take_each<hil_ActuatorOutput>(
          output_reader_, [this](const hil_ActuatorOutput& output, const dds_sample_info_t& info) {
            on_output(output, info);
          });
    }
    check_clock_alive();
    check_clock_conflict();
    if (monotonic_ns() >= next_heartbeat_ns_) publish_status();
    log_rejections();
  }

  // The GUID of a received sample's writer (cached per publication handle: the lookup allocates).
  std::optional<common::RejectionLog::Writer> writer_of(dds_entity_t reader,
                                                        dds_instance_handle_t handle) {
    if (const auto it = writers_.find(handle); it != writers_.end()) return it->second;
    dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader, handle);
    if (endpoint == nullptr) return std::nullopt;
    common::RejectionLog::Writer guid{};
    std::memcpy(guid.data(), endpoint->key.v, guid.size());
    dds_builtintopic_free_endpoint(endpoint);
    if (writers_.size() < 4096) writers_.emplace(handle, guid);
    return guid;
  }
  static common::GuidPrefix prefix_of(const common::RejectionLog::Writer& guid) {
    common::GuidPrefix prefix{};
    std::memcpy(prefix.data(), guid.data(), prefix.size());
    return prefix;
  }
  // The writer of `topic`'s sample is the run's participant of the topic's role (pinned), else
  // the sample is foreign: rejected, counted, logged once (docs/topics.md, "Who may write what").
  bool accept_writer(const char* topic, dds_entity_t reader, const dds_sample_info_t& info) {
    const char* role = common::topics::writer_role(topic);
    if (role == nullptr) return true;
    const auto writer = writer_of(reader, info.publication_handle);
    if (writer && roles_.is_holder(role, prefix_of(*writer))) return true;
    reject(topic, info, common::RejectReason::kForeignWriter,
           "not a writer of this run's " + std::string(role) + ": its samples are not used");
    return false;
  }

  void check_clock_conflict() {
    if (ended_ || run_id_ == 0) return;
    const std::string conflict = roles_.conflict(kClock, 0, monotonic_ns());
    if (!conflict.empty()) {
      fail(conflict + " on domain " + std::to_string(options_.domain_id) +
           " (two runs on one domain id? give each run its own --domain)");
    }
  }

  void log_rejections() {  // at most once a second (RejectionLog::take_summary)
    if (const std::string summary = rejections_.take_summary(monotonic_ns()); !summary.empty()) {
      log_->warn("{}", summary);
    }
  }

  void publish_status() {
    hil_ParticipantStatus s;
    std::memset(&s, 0,
                sizeof s);  // every field this plant does not fill is zero (timing, overruns)
    s.run_id = run_id_;
    copy_bounded(s.participant, kName);
    copy_bounded(s.host, host_);
    s.pid = static_cast<std::int32_t>(getpid());
    s.state = state_;
    s.mode = hil_MODE_LOCKSTEP;
    s.heartbeat = ++heartbeat_;
    s.last_step = last_step_;
    s.rejected_samples = rejections_.total();
    s.foreign_writers = static_cast<std::uint32_t>(rejections_.foreign_writers());
    hil_RejectionCount reasons[common::kRejectReasons];
    const auto counts = rejections_.by_reason();
    std::uint32_t n = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) {
      if (counts[i] == 0) continue;
      std::memset(&reasons[n], 0, sizeof reasons[n]);
      copy_bounded(reasons[n].reason, common::to_string(static_cast<common::RejectReason>(i)));
      reasons[n].count = counts[i];
      ++n;
    }
    s.rejected_by_reason._buffer = n > 0 ? reasons : nullptr;  // not owned: a local array
    s.rejected_by_reason._length = n;
    s.rejected_by_reason._maximum = n;
    s.rejected_by_reason._release = false;
    s.wall_time_ns = monotonic_ns();
    copy_bounded(s.message, message_);
    const dds_return_t rc = dds_write(status_writer_, &s);
    if (rc < 0) log_->warn("status write failed: {}", dds_strretcode(rc));
    next_heartbeat_ns_ = monotonic_ns() + std::chrono::nanoseconds(options_.heartbeat).count();
  }

  void set_state(hil_LifecycleState state, const std::string& message = "") {
    const std::string bounded = message.substr(0, 511);  // ParticipantStatus.message: string<512>
    if (state == state_ && bounded == message_ && heartbeat_ > 0) return;
    state_ = state;
    message_ = bounded;
    log_->debug("state {}{}", state_name(state), message.empty() ? "" : ": " + message);
    if (status_writer_ > 0) publish_status();
  }

  void end(int exit_code, const std::string& reason) {
    if (ended_) return;
    ended_ = true;
    exit_code_ = exit_code;
    if (exit_code == kExitOk) {
      set_state(hil_STATE_FINISHED);
    } else {
      set_state(hil_STATE_ERROR, reason);
      if (!reason.empty()) log_->error("{}", reason);
    }
  }

  void fail(const std::string& message) { end(kExitFailure, message); }

  void check_clock_alive() {
    const bool in_run =
        state_ == hil_STATE_READY || state_ == hil_STATE_RUNNING || state_ == hil_STATE_PAUSED;
    if (!in_run || clock_seen_ns_ == 0 || ended_) return;
    const std::int64_t age_ns = monotonic_ns() - clock_seen_ns_;
    if (age_ns > std::chrono::nanoseconds(options_.peer_lost).count()) {
      fail("lost the clock: no heartbeat for " + std::to_string(age_ns / 1000000) + " ms");
    }
  }

  // Pumps until `condition` holds (true), or the timeout passes, the run ends or a signal comes.
  bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
    const std::int64_t deadline = monotonic_ns() + std::chrono::nanoseconds(timeout).count();
    while (!condition()) {
      if (ended_ || shutdown_requested() || monotonic_ns() >= deadline) return false;
      pump();
    }
    return true;
  }

  int wait_for_end() {
    while (!ended_) {
      pump();
      if (!ended_ && shutdown_requested()) {
        end(kExitInterrupted, "interrupted by signal " + std::to_string(shutdown_signal()));
      }
    }
    return exit_code_;
  }

  // The fields of a RunConfig sample this plant uses, copied out of the loan.
  struct RunConfigCopy {
    std::uint64_t run_id = 0;
    std::string scenario_name, scenario_digest, scenario_toml;
    std::int64_t dt_ns = 0;
    std::uint64_t steps = 0;
    hil_ClockMode mode = hil_CLOCK_MODE_LOCKSTEP;
    std::vector<std::string> required, acknowledging;
  };

  static std::vector<std::string> names(const dds_sequence_string32& seq) {
    std::vector<std::string> out;
    for (std::uint32_t i = 0; i < seq._length; ++i) out.emplace_back(seq._buffer[i]);
    return out;
  }

  static RunConfigCopy copy_config(const hil_RunConfig& c) {
    RunConfigCopy copy;
    copy.run_id = c.run_id;
    copy.scenario_name = c.scenario_name;
    copy.scenario_digest = c.scenario_digest;
    copy.scenario_toml = c.scenario_toml != nullptr ? c.scenario_toml : "";
    copy.dt_ns = c.dt_ns;
    copy.steps = c.steps;
    copy.mode = c.mode;
    copy.required = names(c.required);
    copy.acknowledging = names(c.acknowledging);
    return copy;
  }

  const common::Scenario& accept_run_config() {
    const std::int64_t deadline =
        monotonic_ns() + static_cast<std::int64_t>(options_.config_timeout_s * 1e9);
    std::int64_t next_notice = monotonic_ns() + 2000000000LL;
    std::optional<RunConfigCopy> config;
    while (!config) {
      if (shutdown_requested())
        throw std::runtime_error("interrupted while waiting for the run configuration");
      const std::int64_t now = monotonic_ns();
      if (now >= deadline) {
        throw std::runtime_error("no run configuration on " + std::string(kRunConfig) + " within " +
                                 fmt::format("{:g}", options_.config_timeout_s) +
                                 " s (is hil-clock running on domain " +
                                 std::to_string(options_.domain_id) + "?)");
      }
      if (now >= next_notice) {
        log_->info("waiting for the run configuration from the clock on domain {}",
                   options_.domain_id);
        next_notice = now + 2000000000LL;
      }
      pump();
      // Only the run's one clock configures it (docs/topics.md, "Who may write what"): a second
      // live clock refuses the run; a configuration from another participant is foreign. The
      // clock's status may come after its durable configuration: the configuration waits.
      if (const std::string conflict = roles_.conflict(kClock, 0, monotonic_ns());
          !conflict.empty()) {
        throw std::runtime_error("refusing the run: " + conflict + " on domain " +
                                 std::to_string(options_.domain_id) +
                                 " (two runs on one domain id? give each run its own --domain)");
      }
      take_each<hil_RunConfig>(
          config_reader_, [&](const hil_RunConfig& c, const dds_sample_info_t& info) {
            const auto writer = writer_of(config_reader_, info.publication_handle);
            if (!writer) return;
            const common::GuidPrefix prefix = prefix_of(*writer);
            if (pending_configs_.count(prefix) != 0 || pending_configs_.size() < 8) {
              pending_configs_[prefix] = {copy_config(c), *writer};
            }
          });
      if (const auto clock = roles_.holder(kClock, 0, monotonic_ns())) {
        for (auto it = pending_configs_.begin(); it != pending_configs_.end();) {
          if (it->first == clock->prefix) {
            config = it->second.first;
            ++it;
          } else {
            if (rejections_.count(kRunConfig, it->second.second,
                                  common::RejectReason::kForeignWriter)) {
              log_->warn("rejected {} sample from participant {}: not the clock ({})", kRunConfig,
                         common::to_string(it->first), clock->describe());
            }
            it = pending_configs_.erase(it);
          }
        }
        if (config && !roles_.pin(kClock, 0, monotonic_ns())) config.reset();
      }
    }
    // The configuration is taken once: later samples (another run) are not this process's.
    dds_waitset_detach(waitset_, config_condition_);

    common::Scenario run_scenario;
    try {
      run_scenario = common::parse_scenario(config->scenario_toml,
                                            "run configuration " + std::to_string(config->run_id));
    } catch (const common::ScenarioError& e) {
      refuse(std::string("the run configuration's scenario is invalid: ") + e.what());
    }
    if (common::scenario_digest(run_scenario) != config->scenario_digest) {
      refuse("the run configuration's digest does not match its scenario text");
    }
    if (config->dt_ns != run_scenario.dt_ns() || config->steps != run_scenario.steps()) {
      refuse("the run configuration's dt_ns " + std::to_string(config->dt_ns) + " / steps " +
             std::to_string(config->steps) + " do not match its scenario's");
    }
    if (!options_.scenario.empty()) {
      const common::Scenario mine = common::load_scenario(options_.scenario);  // exit 2 if bad
      if (common::scenario_digest(mine) != config->scenario_digest) {
        refuse("refusing run " + std::to_string(config->run_id) + ": its scenario differs from " +
               options_.scenario + ": " +
               common::describe_scenario_difference(common::to_toml(mine), config->scenario_toml));
      }
    }
    scenario_ = std::move(run_scenario);
    run_id_ = config->run_id;
    dt_ns_ = config->dt_ns;
    steps_ = config->steps;
    for (const auto& who : config->acknowledging) {
      if (who == kName) acknowledging_ = true;
    }
    state_readers_ = 1;  // the controller, and the recorder if it is in the barrier
    for (const auto& who : config->required) {
      if (who == kRecorder) ++state_readers_;
    }
    log_->info("run {}: scenario {} ({}), {} steps of {} ns", run_id_, config->scenario_name,
               config->scenario_digest, steps_, dt_ns_);
    if (config->mode != hil_CLOCK_MODE_LOCKSTEP) {
      log_->warn("run {}: clock mode {} (this plant steps on actuator outputs either way)", run_id_,
                 static_cast<int>(config->mode));
    }
    return scenario_;
  }

  [[noreturn]] void refuse(const std::string& message) {
    set_state(hil_STATE_ERROR, message);
    // The refusal must reach the clock before this participant goes (bounded).
    dds_wait_for_acks(status_writer_, DDS_MSECS(500));
    throw RunRefused(message);
  }

  void on_tick(const hil_ClockTick& tick, const dds_sample_info_t& info) {
    if (run_id_ == 0) return;  // no run yet: no clock pinned, nothing to judge by
    if (!accept_writer(kControl, control_reader_, info)) return;
    if (tick.stamp.run_id != run_id_) {
      reject(kControl, info, common::RejectReason::kOtherRun,
             "run " + std::to_string(tick.stamp.run_id) + ", expected " + std::to_string(run_id_));
      return;
    }
    switch (tick.kind) {
      case hil_TICK_STEP:
        if (tick.stamp.step == 0) {
          set_state(hil_STATE_RUNNING);
          if (state_writer_ > 0 && !published_initial_) {
            published_initial_ = true;
            publish_state(0);
          }
        }
        break;
      case hil_TICK_PAUSE:
        set_state(hil_STATE_PAUSED);
        break;
      case hil_TICK_RESUME:
        set_state(hil_STATE_RUNNING);
        break;
      case hil_TICK_STOP:
        if (tick.abort) {
          end(kExitFailure, "the clock aborted the run");
        } else {
          end(kExitOk, "");
        }
        break;
    }
  }

  // Counted by reason; logged in full the first time for its (topic, writer, reason), then in the
  // once-a-second summary (RejectionLog).
  void reject(const char* topic, const dds_sample_info_t& info, common::RejectReason reason,
              const std::string& why) {
    const dds_entity_t reader =
        std::strcmp(topic, kActuatorOutput) == 0 ? output_reader_ : control_reader_;
    const auto writer = writer_of(reader, info.publication_handle);
    if (!rejections_.count(topic, writer.value_or(common::RejectionLog::Writer{}), reason)) return;
    log_->warn(
        "rejected {} sample from writer {}: {} ({}; more of this kind are counted in the "
        "once-a-second summary)",
        topic, writer_guid(reader, info.publication_handle), why, common::to_string(reason));
  }

  bool accept_stamp(const hil_StepStamp& stamp, const char* topic, const dds_sample_info_t& info,
                    std::optional<std::uint64_t> expected_step) {
    if (stamp.run_id != run_id_) {
      reject(topic, info, common::RejectReason::kOtherRun,
             "run " + std::to_string(stamp.run_id) + ", expected " + std::to_string(run_id_));
      return false;
    }
    if (expected_step && stamp.step != *expected_step) {
      reject(topic, info, common::RejectReason::kStep,
             "step " + std::to_string(stamp.step) + ", expected " + std::to_string(*expected_step));
      return false;
    }
    if (stamp.t_ns != static_cast<std::int64_t>(stamp.step) * dt_ns_) {
      reject(topic, info, common::RejectReason::kStep,
             "t_ns " + std::to_string(stamp.t_ns) + " is not step x dt");
      return false;
    }
    return true;
  }

  // --- the plant: the same core, disturbances and schedule as hil-plant ------------------------

  void make_plant_endpoints(const common::Scenario& scenario) {
    plant_.emplace(common::make_plant(scenario));
    d_w_.emplace(scenario.d_w);
    d_n_.emplace(scenario.d_n);
    dt_s_ = static_cast<double>(dt_ns_) * 1e-9;
    state_writer_ = domain_->writer(hil_PlantState_desc, kPlantState, per_step_qos());
    output_reader_ = domain_->reader(hil_ActuatorOutput_desc, kActuatorOutput, per_step_qos());
    attach(output_reader_);
  }

  bool wait_for_peers() {
    return wait_until(
        [this] {
          // The actuator of this run, known from its status and pinned (docs/topics.md).
          return matched_readers(state_writer_) >= state_readers_ &&
                 matched_writers(output_reader_) >= 1 &&
                 roles_.pin(common::names::kActuator, run_id_, monotonic_ns());
        },
        options_.match_timeout);
  }

  void publish_state(std::uint64_t step) {
    const plant::State& x = plant_->state();
    const double t_s = common::step_time_s(step, dt_ns_);
    hil_PlantState s;
    std::memset(&s, 0, sizeof s);
    s.stamp.run_id = run_id_;
    s.stamp.step = step;
    s.stamp.t_ns = static_cast<std::int64_t>(step) * dt_ns_;
    s.gamma_rad = x.gamma_rad;
    s.theta_rad = x.theta_rad;
    s.q_radps = x.q_radps;
    s.alpha_rad = x.theta_rad - x.gamma_rad;
    s.d_w_radps = d_w_->value(t_s);
    s.d_n_radps2 = d_n_->value(t_s);
    const dds_return_t rc = dds_write(state_writer_, &s);
    if (rc < 0)
      fail("PlantState " + std::to_string(step) + ": write failed: " + dds_strretcode(rc));
  }

  void on_output(const hil_ActuatorOutput& output, const dds_sample_info_t& info) {
    if (ended_) return;
    if (!accept_writer(kActuatorOutput, output_reader_, info)) return;
    // The actuator's safe command at the end of the run (status bit 16, ActuatorOutput.idl): not a
    // step's output; this plant steps only in the barrier, so it has nothing to hold.
    if ((output.status & 16u) != 0u) return;
    if (!accept_stamp(output.stamp, kActuatorOutput, info, next_step_)) return;
    if (!std::isfinite(output.delta_rad) || std::fabs(output.delta_rad) > kMaxDeflectionRad) {
      reject(kActuatorOutput, info, common::RejectReason::kValue,
             "delta_rad " + std::to_string(output.delta_rad) + " is not finite or beyond 90 deg");
      return;
    }
    const std::int64_t start = monotonic_ns();
    const std::uint64_t k = next_step_++;
    plant_->step(common::step_time_s(k, dt_ns_), dt_s_, output.delta_rad);
    if (k + 1 < steps_) {
      if (plant::state_runaway(plant_->state())) {
        fail("diverged: plant state left |angle| <= 90 deg at step " + std::to_string(k + 1));
        return;
      }
      publish_state(k + 1);  // data in flight: nobody uses it before tick k+1
    }
    ack(k, monotonic_ns() - start);
  }

  void ack(std::uint64_t step, std::int64_t compute_ns) {
    last_step_ = step;
    if (!acknowledging_) return;
    hil_StepAck a;
    std::memset(&a, 0, sizeof a);
    a.stamp.run_id = run_id_;
    a.stamp.step = step;
    a.stamp.t_ns = static_cast<std::int64_t>(step) * dt_ns_;
    copy_bounded(a.participant, kName);
    a.compute_ns = compute_ns;
    a.ok = true;
    const dds_return_t rc = dds_write(ack_writer_, &a);
    if (rc < 0) fail("StepAck " + std::to_string(step) + ": write failed: " + dds_strretcode(rc));
  }

  const PlantOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  const std::string host_;
  std::unique_ptr<Domain> domain_;
  dds_entity_t waitset_ = 0;
  long pump_delay_ms_ = 0;  // HIL_FAULT_PUMP_DELAY_MS
  dds_entity_t ack_writer_ = 0, status_writer_ = 0, state_writer_ = 0;
  dds_entity_t config_reader_ = 0, status_reader_ = 0, control_reader_ = 0, output_reader_ = 0;
  dds_entity_t config_condition_ = 0;

  // Status.
  hil_LifecycleState state_ = hil_STATE_STARTING;
  std::string message_;
  std::uint64_t heartbeat_ = 0;
  std::uint64_t last_step_ = 0;
  // Who holds which role, and what was rejected (docs/topics.md, "Who may write what").
  common::RoleBook roles_{
      std::chrono::duration_cast<std::chrono::nanoseconds>(options_.peer_lost).count()};
  common::RejectionLog rejections_;
  std::map<dds_instance_handle_t, common::RejectionLog::Writer> writers_;
  // The latest configuration of each writer (a few) and its GUID, until the clock is known.
  std::map<common::GuidPrefix, std::pair<RunConfigCopy, common::RejectionLog::Writer>>
      pending_configs_;
  std::int64_t next_heartbeat_ns_ = 0;
  std::int64_t clock_seen_ns_ = 0;

  // Run.
  common::Scenario scenario_;
  std::uint64_t run_id_ = 0;
  std::int64_t dt_ns_ = 0;
  double dt_s_ = 0;
  std::uint64_t steps_ = 0;
  bool acknowledging_ = false;
  std::uint32_t state_readers_ = 1;
  bool ended_ = false;
  int exit_code_ = kExitOk;

  // Plant.
  std::optional<plant::LongitudinalPlant> plant_;
  std::optional<plant::Disturbance> d_w_, d_n_;
  std::uint64_t next_step_ = 0;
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
