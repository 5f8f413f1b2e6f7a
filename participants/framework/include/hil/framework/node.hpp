// The runtime every lockstep participant shares (plant, actuator, controller, recorder): its DDS
// participant, the run configuration handshake, the status heartbeat, the clock's ticks, step
// acknowledgements, sample checks and the end of the run. The protocol is docs/lockstep.md.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/logger.h>

#include "hil/ClockTick.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ParticipantStatus.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/RunConfig.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAck.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/common/dds/participant.hpp"
#include "hil/common/lifecycle.hpp"
#include "hil/common/names.hpp"
#include "hil/common/process.hpp"
#include "hil/common/protocol/stamp.hpp"
#include "hil/common/protocol/watchdog.hpp"
#include "hil/common/realtime_options.hpp"
#include "hil/common/timing.hpp"
#include "hil/common/trust.hpp"
#include "hil/framework/node_options.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::common {

void add_node_options(CLI::App& app, NodeOptions& options);

// Thrown when a node refuses the run (configuration mismatch): exit status 2.
class RunRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// History depth of the per-step data topics in real-time mode (NodeRuntime::data_qos).
inline constexpr std::int32_t kRealtimeDataDepth = 256;

// "STARTING", "READY", "RUNNING", "PAUSED", "FINISHED" or "ERROR" (the name table by value is
// hil/common/lifecycle.hpp's, shared with the Cyclone plant).
inline const char* lifecycle_state_name(hil::LifecycleState state) {
  return lifecycle_state_name(static_cast<long>(state));
}

// The IDL form of a lifecycle phase, and back (ParticipantStatus.state).
hil::LifecycleState to_idl_state(LifecyclePhase phase);
LifecyclePhase to_phase(hil::LifecycleState state);

// ParticipantStatus.rejected_samples, rejected_by_reason and foreign_writers from a rejection
// log, plus the samples of this process that did not deserialize (reason "undecodable").
void fill_rejections(hil::ParticipantStatus& status, const RejectionLog& rejections);

// The IDL form of a timing summary (TimingSummary.idl).
hil::TimingSummary to_idl(const TimingStats& stats);

// The ParticipantStatus of one process (topic hil/participant/status): published every `period` by
// its own thread (the heartbeat) and at once on a change of state. `fill` sets the fields that
// change (run id, last step, counters) just before each publication; `every_10ms` runs on the
// heartbeat thread between publications (a watchdog), never behind a write that blocks. Nothing is
// published before start().
class StatusPublisher {
 public:
  StatusPublisher(dds::Participant& participant, const std::string& name,
                  std::chrono::milliseconds period,
                  std::function<void(hil::ParticipantStatus&)> fill,
                  std::function<void()> every_10ms = {});
  ~StatusPublisher();  // stops the heartbeat thread (no final sample: call publish() for that)
  void start();        // starts the heartbeat thread
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  // Returns false (and publishes nothing) if state and message are unchanged.
  bool set_state(hil::LifecycleState state, const std::string& message);
  // The same without publishing (the caller publishes, outside its own locks).
  bool update_state(hil::LifecycleState state, const std::string& message);
  hil::LifecycleState state() const;
  void publish();
  void stop();
  // Waits (bounded) until the readers acknowledged what was published: a final ERROR must reach the
  // clock before this process deletes its participant.
  void wait_delivered(std::chrono::milliseconds timeout);

 private:
  void loop();

  const std::chrono::milliseconds period_;
  const std::function<void(hil::ParticipantStatus&)> fill_;
  const std::function<void()> every_10ms_;
  dds::Writer<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> writer_;
  mutable std::mutex mutex_;
  hil::ParticipantStatus status_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class NodeRuntime {
 public:
  // Creates the participant (named after the node) from the transport options, the status writer
  // (heartbeat thread at NodeTiming::heartbeat), and the readers of run config and clock status.
  NodeRuntime(std::string name, const NodeOptions& options, std::shared_ptr<spdlog::logger> log,
              NodeTiming timing = {});
  ~NodeRuntime();
  NodeRuntime(const NodeRuntime&) = delete;
  NodeRuntime& operator=(const NodeRuntime&) = delete;

  const std::string& name() const { return name_; }
  dds::Participant& participant() { return *participant_; }
  spdlog::logger& log() { return *log_; }

  // Waits (bounded) for the run configuration. If the node was given --scenario, the
  // configuration's digest must equal the node's own scenario's, else RunRefused naming the first
  // difference (the status says ERROR with that message). Without --scenario, the configuration's
  // scenario is used. Throws std::runtime_error on timeout or shutdown.
  const Scenario& accept_run_config();
  const Scenario& scenario() const { return scenario_; }
  std::uint64_t run_id() const { return run_id_; }
  const hil::RunConfig& run_config() const { return run_config_; }
  // Real-time mode (RunConfig.mode, docs/realtime.md): ticks come on the wall clock whatever the
  // acks; the node measures its timing and publishes it in its status.
  bool realtime() const { return realtime_.load(); }
  // The QoS of the per-step data topics (state, command, output, reference, diagnostics). Lockstep
  // keeps at most two samples per topic in flight; in real time the chain can fall behind the
  // ticks (an overrun, a stalled process) and a keep-last writer would drop a sample a slow reader
  // has not acknowledged yet, so the depth is kRealtimeDataDepth.
  dds::QosPreset data_qos() const;
  // Whether `participant` is a free-running rig of this run (RunConfig.free_running).
  bool free_running(const std::string& participant) const;

  // Real-time timing, published in the status (TimingSummary fields). ack() adds compute_ns.
  void record_state_to_delta(std::int64_t ns) { state_to_delta_.add(ns); }

  // A free-running rig's loop: once the run has started (tick 0), calls `period(n)` at the wall-
  // clock deadlines t0 + n dt (CLOCK_MONOTONIC, absolute: no drift) on a thread of its own, until
  // the run ends. A period that ends after the next deadline has overrun: counted, and the missed
  // deadlines are skipped (n jumps), so n dt stays the rig's wall time since t0. Joined before the
  // participant is deleted.
  void start_free_running(std::function<void(std::uint64_t n)> period);

  // Subscribes to every tick (topic hil/clock/tick); `on_tick` runs in the DDS listener thread for
  // each TICK_STEP of this run. Only a node whose schedule joins the ticks subscribes (StepInput,
  // hil/framework/step_input.hpp, does it for the node: the controller, a rig's consumers); every
  // runtime reads hil/clock/control anyway: its TICK_STEP 0 reaches `on_tick` too (if set),
  // TICK_STOP ends the run (wait_for_end returns), TICK_PAUSE and TICK_RESUME update the status.
  // Call before READY. With every_step = false only TICK_STEP 0 (the start, from hil/clock/control)
  // reaches `on_tick`.
  void subscribe_ticks(std::function<void(const hil::ClockTick&)> on_tick, bool every_step = true);
  // Publishes "done through step k" (topic hil/clock/ack) if this node is in
  // RunConfig.acknowledging; the others' completion is implied by causality (docs/lockstep.md), so
  // they publish nothing. Acks are cumulative: in lockstep with a grant window W >= 2, a step k
  // below g - floor(W/2) (g: the highest grant this node knows) is not published, the clock
  // waiting for none of them.
  void ack(std::uint64_t step, std::int64_t compute_ns, bool ok = true);

  // The participant's lifecycle (hil/common/lifecycle.hpp): every change of state goes through
  // one state machine with legal transitions only, and is published at once. `message` becomes the
  // status message (the reason of an ERROR). Any thread.
  Lifecycle::Transition apply(LifecycleEvent event, const std::string& message = "");
  LifecyclePhase phase() const;
  bool started() const;  // tick 0 of this run was seen

  // What the participant needs matched before it is READY: `missing()` returns "" when every
  // endpoint is matched, else what is missing ("controller on hil/plant/state, ..."). Set by the
  // node before wait_for_peers().
  void set_peer_check(std::function<std::string()> missing) { peer_check_ = std::move(missing); }
  // Waits until the peer check passes, then READY. The status message says what it waits for
  // meanwhile (the clock's waiting line shows it). No timeout of its own: it ends when the clock
  // stops the run (its --wait-timeout-s), the clock is lost, or a signal; then it returns and
  // wait_for_end() gives the exit status. The fault hook HIL_FAULT_READY_DELAY_MS (environment)
  // delays READY after the match, to force the order "tick 0 before READY" in a test.
  void wait_for_peers();

  // The watchdog of a latest-sample input (a free-running rig's samples, docs/rig-integration.md):
  // `topic` from `writer` (a role name). A step that uses a sample older than max_age_periods x dt
  // counts as stale (ParticipantStatus.stale_inputs); no new sample for `silence_s` while running
  // fails the run, naming the writer. Call before READY.
  void watch_latest_input(const char* topic, const std::string& writer, double max_age_periods,
                          double silence_s);
  // A sample of the watched input was accepted (listener thread).
  void latest_input_arrived(std::int64_t arrival_ns);
  // A step used the latest sample, which arrived at `arrival_ns`: its age is recorded (input_age)
  // and judged against the limit.
  void latest_input_used(std::int64_t arrival_ns, std::int64_t now_ns);
  std::uint64_t stale_inputs() const { return input_watchdog_.stale_inputs(); }

  // Who may write each topic (docs/topics.md, "Who may write what"): only the participant that
  // holds the topic's role in this run (the clock for ticks and the run configuration, the plant
  // for hil/plant/state, ...), as its ParticipantStatus made it known and require_role() pinned
  // it before READY. A sample from any other writer (another vendor's participant, a stray
  // process, a second run on the domain) is never used: rejected as foreign_writer, counted, and
  // logged once per writer. Call first thing on every sample. Any thread, cannot fail.
  bool accept_writer(const char* topic, const dds::SampleInfo& info) noexcept;
  // The node uses samples of `role`: READY waits until exactly one live participant of this run
  // claims it (its status), and pins that one for the rest of the run. Call before READY. Two
  // claimants are the clock's to refuse (it names both); the node waits meanwhile.
  void require_role(const char* role);
  // Whether a status (or any sample) that names `role` may be believed: true unless the role is
  // pinned to another participant than the sample's writer (a foreign status that says "plant").
  bool from_role_holder(const std::string& role, const dds::SampleInfo& info) const noexcept;
  // The run's participant holding `role` (pinned), if any: for messages.
  std::optional<RoleClaim> role_holder(const char* role) const { return roles_.pinned(role); }
  // Waits (bounded) until the status readers acknowledged the last status sample.
  void wait_status_delivered(std::chrono::milliseconds timeout);
  // A sample of step `step` came from a participant that computes only granted steps (the actuator,
  // the controller): the grant is at least `step`. A node that does not read every tick learns the
  // grant this way, for its cumulative acks (ack()).
  void note_granted(std::uint64_t step) {
    std::uint64_t known = latest_grant_.load();
    while (step > known && !latest_grant_.compare_exchange_weak(known, step)) {
    }
  }
  void set_last_step(std::uint64_t step) { last_step_.store(step); }
  // Samples not used: rejected by a check, or (process-wide) undecodable.
  std::uint64_t rejected() const { return rejections_.total() + dds::undecodable_samples(); }
  const RejectionLog& rejections() const { return rejections_; }

  // Checks a received sample's stamp: its run must be this run, and its step `expected_step`
  // (pass the step the node is computing). On a mismatch logs "rejected <topic> sample from writer
  // <guid>: <why>", counts it and returns false.
  bool accept_stamp(const hil::StepStamp& stamp, const char* topic, const dds::SampleInfo& info,
                    std::optional<std::uint64_t> expected_step);
  // The check for a sample of a free-running rig: the run must be this run and the step must be
  // newer than `last_step` (if any); t_ns is the rig's own (not checked against step x dt).
  bool accept_rig_stamp(const hil::StepStamp& stamp, const char* topic, const dds::SampleInfo& info,
                        std::optional<std::uint64_t> last_step);
  // Counts and logs a stamp the protocol's checks refused (protocol::StampVerdict), and returns
  // whether it was accepted. In real time a step behind the topic's own writer is lost for good
  // (its history overflowed): the run fails saying so, instead of at the step timeout.
  bool judge_stamp(const protocol::StampVerdict& verdict, const char* topic,
                   const dds::SampleInfo& info);
  // Counts a rejected sample by reason and logs it, in full the first time for its (topic,
  // writer, reason), then in the once-a-second summary (RejectionLog): a flood of bad samples
  // costs a counter each, not a log line. `why` is built only for the line logged in full.
  void reject(const char* topic, const dds::SampleInfo& info, RejectReason reason,
              const std::function<std::string()>& why) noexcept;
  void reject(const char* topic, const dds::SampleInfo& info, RejectReason reason,
              const std::string& why) noexcept {
    reject(topic, info, reason, [&why] { return why; });
  }

  // Polls `condition` every 10 ms until it holds (true), or the timeout passes, the run ends or a
  // shutdown is requested (false). For bounded waits that must still react to TICK_STOP and
  // signals.
  bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

  // The node's safe state (the actuator's safe command): run once by run_node_main when the run
  // has ended, however it ended (stop, abort, lost clock or peer, signal, failure), on the main
  // thread, before the participant is deleted. A SIGKILL runs nothing: a rig must also watch the
  // clock itself (docs/rig-integration.md).
  void set_end_hook(std::function<void()> hook) { end_hook_ = std::move(hook); }
  void run_end_hook();

  // Ends the run with an error: status ERROR with `message`, wait_for_end returns kExitFailure.
  void fail(const std::string& message);
  // Blocks until TICK_STOP (exit 0, or 1 if the clock aborted), fail() (1), the clock's heartbeat
  // lost for NodeTiming::peer_lost after the run started (1), or SIGINT/SIGTERM (130).
  int wait_for_end();
  bool ended() const { return ended_.load(); }

 private:
  void check_clock_alive();
  void check_latest_input();
  void check_clock_conflict();
  void log_rejections();
  void on_tick_sample(const hil::ClockTick& tick, const dds::SampleInfo& info);
  void end(int exit_code, const std::string& reason);

  const std::string name_;
  const NodeOptions options_;
  const NodeTiming timing_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<dds::Participant> participant_;
  dds::Writer<hil::StepAck, hil::StepAckPubSubType> ack_writer_;
  dds::Reader<hil::RunConfig, hil::RunConfigPubSubType> config_reader_;
  dds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
  dds::Reader<hil::ClockTick, hil::ClockTickPubSubType> control_reader_;
  dds::Reader<hil::ClockTick, hil::ClockTickPubSubType> tick_reader_;
  bool acknowledging_ = false;
  // Set once by accept_run_config (read by the heartbeat thread).
  std::atomic<bool> realtime_{false};
  std::atomic<bool> self_free_running_{false};

  SharedDurationHistogram compute_, state_to_delta_, input_age_;
  std::atomic<std::uint64_t> overruns_{0};      // this node's, as the clock counts them
  std::atomic<std::uint64_t> rig_overruns_{0};  // a free-running rig's own missed periods
  std::atomic<bool> stop_free_running_{false};
  std::thread free_running_thread_;

  std::function<void(const hil::ClockTick&)> on_tick_;
  std::function<std::string()> peer_check_;
  std::function<void()> end_hook_;

  mutable std::mutex lifecycle_mutex_;
  Lifecycle lifecycle_;

  // The latest-sample input's watchdog (watch_latest_input).
  protocol::LatestInputWatchdog input_watchdog_;

  // Who holds which role (accept_writer, require_role), and what was rejected.
  RoleBook roles_;
  RejectionLog rejections_;
  std::vector<const char*> required_roles_;  // set before READY

  Scenario scenario_;
  hil::RunConfig run_config_;
  std::atomic<std::uint64_t> run_id_{0};

  std::unique_ptr<StatusPublisher> status_;
  std::atomic<std::uint64_t> last_step_{0};
  std::atomic<std::uint64_t> latest_grant_{0};  // the highest TICK_STEP of this run (its grant)
  std::atomic<std::int64_t> clock_seen_ns_{0};  // monotonic ns of the clock's last heartbeat

  std::mutex end_mutex_;
  std::condition_variable end_changed_;
  std::atomic<bool> ended_{false};
  int exit_code_ = 0;
  std::string end_reason_;
};

// The main() of every lockstep node: parses the node flags, makes the named logger, installs the
// signal handlers, creates the runtime, accepts the run configuration, lets `make_node` build the
// node (its endpoints; it waits for its peers and throws if they do not come), publishes READY, and
// waits for the end of the run. The participant is deleted before the node, so no callback outlives
// it. Exit status: 0 finished, 1 failed, 2 bad flags / bad scenario / refused configuration, 130
// signal.
// `add_options` registers the node's own flags (hil-plant's mock-rig faults), if any. The node
// sets its peer check (NodeRuntime::set_peer_check) in `make_node`; run_node_main waits for the
// peers (NodeRuntime::wait_for_peers) after it.
using NodeFactory = std::function<std::shared_ptr<void>(NodeRuntime&, const Scenario&)>;
int run_node_main(int argc, char** argv, const std::string& name, const std::string& description,
                  const NodeFactory& make_node,
                  const std::function<void(CLI::App&)>& add_options = {});

}  // namespace hil::common
