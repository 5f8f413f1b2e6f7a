// The participant's runtime on Cyclone DDS: the binding of the step protocol's runtime part
// (docs/lockstep.md: status heartbeat, run configuration, control ticks, acks, writer pinning,
// rejections, clock watchdog) to Cyclone's C API. Every decision is the DDS-free protocol's, the
// one the Fast DDS participants take too: the lifecycle (hil/common/lifecycle.hpp), who may write
// what and what was rejected (hil/common/trust.hpp), the stamp verdicts
// (hil/common/protocol/stamp.hpp), the ack rule and the clock watchdog
// (hil/common/protocol/watchdog.hpp). What is here is Cyclone's: the domain and its entities, the
// waitset that polls them, the C samples and their loans, writer GUIDs from publication handles.
//
// One thread: everything, the participant's own samples included, is taken in pump() (no
// listeners, so no locks).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <dds/dds.h>
#include <spdlog/logger.h>

#include "hil/common/lifecycle.hpp"
#include "hil/common/protocol/stamp.hpp"
#include "hil/common/trust.hpp"
#include "hil/cyclone/plant_participant.hpp"
#include "hil/cyclone/support.hpp"
#include "hil/scenario/scenario.hpp"
#include "hil_c/ClockTick.h"
#include "hil_c/RunConfig.h"

namespace hil::cyclone {

// Refused configuration: exit status 2 (the status says ERROR with the reason).
class RunRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The fields of a RunConfig sample the participant uses, copied out of the loan.
struct RunConfigCopy {
  std::uint64_t run_id = 0;
  std::string scenario_name, scenario_digest, scenario_toml;
  std::int64_t dt_ns = 0;
  std::uint64_t steps = 0;
  hil_ClockMode mode = hil_CLOCK_MODE_LOCKSTEP;
  std::vector<std::string> required, acknowledging, free_running;
  std::uint32_t grant_window = 1;
};
// Whether `who` is among `names` (RunConfig.required, acknowledging, free_running).
bool listed(const std::vector<std::string>& names, const std::string& who);

class Runtime {
 public:
  Runtime(const char* name, const PlantOptions& options, std::shared_ptr<spdlog::logger> log);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  // The roles whose statuses are recorded besides the clock's (RoleBook::watch): before start().
  void watch_role(const char* role);
  // The participant and the protocol's own endpoints (ack writer; run configuration, status and
  // control readers; status writer); publishes STARTING, then the heartbeat.
  void start();
  // Waits for the run configuration of the run's one clock (bounded) and checks it against its
  // scenario and --scenario: the scenario of the run. Throws RunRefused (status ERROR, delivered),
  // common::ScenarioError (a bad --scenario file) or std::runtime_error.
  const common::Scenario& accept_run_config();
  // Refuses the run: status ERROR with `message`, delivered (bounded), then throws RunRefused.
  [[noreturn]] void refuse(const std::string& message);

  Domain& domain() { return *domain_; }
  const std::shared_ptr<spdlog::logger>& log() const { return log_; }
  // A reader of the participant's own: pump() wakes on its data and calls `take`, after the
  // runtime's status and control samples.
  void attach(dds_entity_t reader, std::function<void()> take);
  // Each TICK_STEP of the run on the control topic (tick 0), after the lifecycle's start.
  void on_tick_step(std::function<void(std::uint64_t step)> on_tick) {
    on_tick_ = std::move(on_tick);
  }

  // One turn of the event loop: waits (at most 10 ms, at most until the next heartbeat) for data,
  // takes the status, control and attached readers' samples, then the heartbeat, the watchdogs and
  // the rejection summary.
  void pump();
  // Pumps until `condition` holds (true), or the timeout passes, the run ends or a signal comes.
  bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout);
  // Pumps until the run ends (a signal ends it): the exit status.
  int wait_for_end();

  // The lifecycle (common::Lifecycle); the status follows each change, and `message` with it.
  void apply(common::LifecycleEvent event, const std::string& message = "");
  common::LifecyclePhase phase() const { return lifecycle_.phase(); }
  void end(int exit_code, const std::string& reason);
  void fail(const std::string& message) { end(kExitFailure, message); }
  bool ended() const { return ended_; }
  int exit_code() const { return exit_code_; }
  // The final status (FINISHED, or ERROR with its reason), delivered (bounded) before the
  // participant goes; nothing if the status writer was never made.
  void publish_final_status();
  bool has_status_writer() const { return status_writer_ > 0; }

  // The writer of `topic`'s sample is the run's participant of the topic's role (pinned), else the
  // sample is foreign: rejected, counted, logged once (docs/topics.md, "Who may write what").
  bool accept_writer(const char* topic, dds_entity_t reader, const dds_sample_info_t& info);
  // A stamp's verdict (protocol::check_*): true if accepted, else the sample is rejected.
  bool judge_stamp(const common::protocol::StampVerdict& verdict, const char* topic,
                   dds_entity_t reader, const dds_sample_info_t& info);
  // Counted by reason; logged in full the first time for its (topic, writer, reason), then in the
  // once-a-second summary (RejectionLog).
  void reject(const char* topic, dds_entity_t reader, const dds_sample_info_t& info,
              common::RejectReason reason, const std::string& why);
  // Pins the run's holder of `role` (RoleBook::pin): false while there is none.
  bool pin_role(const char* role);

  // The run (after accept_run_config).
  const RunConfigCopy& config() const { return config_; }
  std::uint64_t run_id() const { return config_.run_id; }
  // The ack of `step` (StepAck, if the run lists this participant as acknowledging and the ack is
  // due: protocol::ack_due); the status's last step.
  void ack(std::uint64_t step, std::int64_t compute_ns, bool ok = true);

 private:
  dds_entity_t attach_condition(dds_entity_t reader);
  std::optional<common::RejectionLog::Writer> writer_of(dds_entity_t reader,
                                                        dds_instance_handle_t handle);
  static common::GuidPrefix prefix_of(const common::RejectionLog::Writer& guid);
  void take_status();
  void take_control();
  void on_tick(const hil_ClockTick& tick, const dds_sample_info_t& info);
  void check_clock_alive();
  void check_clock_conflict();
  void log_rejections();
  void publish_status();
  std::optional<RunConfigCopy> take_config_of_clock();
  common::Scenario checked_scenario(const RunConfigCopy& config);
  std::string peers_text() const;
  std::string two_clocks(const std::string& conflict) const;

  const char* const name_;
  const PlantOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  const std::string host_;
  std::unique_ptr<Domain> domain_;
  dds_entity_t waitset_ = 0;
  long pump_delay_ms_ = 0;  // HIL_FAULT_PUMP_DELAY_MS
  dds_entity_t ack_writer_ = 0, status_writer_ = 0;
  dds_entity_t config_reader_ = 0, status_reader_ = 0, control_reader_ = 0;
  dds_entity_t config_condition_ = 0;
  std::vector<std::function<void()>> takes_;  // the attached readers'
  std::function<void(std::uint64_t)> on_tick_;

  // Status.
  common::Lifecycle lifecycle_;
  std::string message_;
  std::uint64_t heartbeat_ = 0;
  std::uint64_t last_step_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  // Who holds which role, and what was rejected (docs/topics.md, "Who may write what").
  common::RoleBook roles_;
  common::RejectionLog rejections_;
  std::map<dds_instance_handle_t, common::RejectionLog::Writer> writers_;
  // The latest configuration of each writer (a few) and its GUID, until the clock is known.
  std::map<common::GuidPrefix, std::pair<RunConfigCopy, common::RejectionLog::Writer>>
      pending_configs_;
  std::int64_t clock_seen_ns_ = 0;
  std::uint64_t latest_grant_ = 0;  // the highest TICK_STEP of this run seen

  // Run.
  RunConfigCopy config_;
  common::Scenario scenario_;
  bool acknowledging_ = false;
  bool realtime_ = false;
  bool ended_ = false;
  int exit_code_ = kExitOk;
};

}  // namespace hil::cyclone
