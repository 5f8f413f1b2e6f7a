// hil-rig-adapter-template: a template rig adapter for the PLANT role, free-running
// (docs/rig-integration.md, docs/realtime.md; README.md next to this file). A lab copies this
// folder, replaces rig_io.hpp (the rig's I/O) with its own, and has a plant rig for a run:
//
//   hil-run SCENARIO --mode realtime --free-running plant --external plant   # prints the domain
//   hil-rig-adapter-template --domain N                                     # this program
//
// It speaks the testbench protocol against the IDL types (idl/hil/*.idl) without the node runtime
// (hil::common::NodeRuntime), so that everything a rig must do is in this file; its rules are the
// testbench's own (the lifecycle state machine, the period clock, the clock watch of hil_protocol):
//   1. participant "plant"; read hil/run/config (bounded wait); refuse anything but a real-time run
//      that lists "plant" in RunConfig.free_running (status ERROR, exit 2);
//   2. publish ParticipantStatus every 100 ms, and at once on every change of state;
//   3. STARTING -> READY once its endpoints are matched -> RUNNING on TICK_STEP 0 of the run;
//      then TICK_PAUSE, TICK_RESUME and TICK_STOP on hil/clock/control;
//   4. every period n of its own wall clock (t0 + n dt): the latest ActuatorOutput to the elevator,
//      the aircraft's state back, PlantState stamped step n, t_ns = n dt;
//   5. watch the clock's heartbeat (500 ms); 6. SIGINT/SIGTERM; 7. the safe state on every end.
// Exit status: 0 finished, 1 failed (no configuration, lost the clock, aborted run), 2 refused the
// run, 130 interrupted.
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/common/dds/all.hpp"    // the project's participant factory, transport profiles, QoS
#include "hil/common/lifecycle.hpp"  // the lifecycle state machine every participant uses
#include "hil/common/names.hpp"      // the topics and roles of the contract
#include "hil/common/process.hpp"    // flags, logger, Shutdown (SIGINT/SIGTERM), monotonic_ns
#include "hil/common/protocol/watchdog.hpp"  // the rig's period clock, the clock watch
#include "hil/common/timing.hpp"             // DurationHistogram: the input age, in the status
#include "hil/common/trust.hpp"  // RoleBook, RejectionLog: who may write what (docs/topics.md)

#include "hil/scenario/plant_state_fields.hpp"  // PlantState from one table, as every plant's
#include "rig_io.hpp"                           // the rig's I/O: the part a lab replaces

namespace {

namespace hdds = hil::common::dds;
using hil::common::monotonic_ns;
using namespace std::chrono_literals;

// The contract's names (docs/topics.md): the topics, and the roles this rig is (plant) and hears
// from (the clock; the actuator, whose samples it steps on).
namespace topics = hil::common::topics;
using hil::common::names::kActuator;
using hil::common::names::kClock;
using hil::common::names::kPlant;
// The per-step data QoS of a real-time run is per_step_qos(256): reliable, volatile, keep-last
// 256, liveliness 200 ms (NodeRuntime::data_qos, hil::common::kRealtimeDataDepth).
constexpr std::int32_t kDataDepth = 256;
constexpr double kMaxAngleRad = 3.14159265358979323846 / 2.0;  // 90 deg: the consumers' bound
// ActuatorOutput.status bit 16 (the value 16, after 1, 2, 4, 8 of the actuator stages;
// hil::actuator::kSafeState): the actuator's safe-state command, its last sample of the run, not
// the output of a step: applied, but not counted as a step's sample.
constexpr std::uint32_t kSafeStateBit = 16u;
// A period whose elevator arrived more than this many periods ago holds a stale input: counted in
// ParticipantStatus.stale_inputs, judged by the testbench (hil-run --stale plant=hard fails the
// run). 5 as the scenario's watchdog.output_max_age_periods (its default) for hil-plant.
constexpr std::int64_t kStaleAfterPeriods = 5;

// The lifecycle (idl/hil/ParticipantStatus.idl): the testbench's own state machine
// (hil/common/lifecycle.hpp, the one every participant uses), so a READY that comes late never
// overwrites RUNNING and nothing leaves FINISHED or ERROR; here with the status message, the exit
// status and a wake-up for the heartbeat. Events come from DDS listener threads and the main
// thread.
using hil::common::LifecycleEvent;
class Lifecycle {
 public:
  bool on(LifecycleEvent event) {  // true if the state changed
    std::lock_guard<std::mutex> lock(mutex_);
    const bool starts = event == LifecycleEvent::kStarted && !machine_.started();
    if (!machine_.apply(event).changed()) return false;
    if (starts) t0_ns_ = monotonic_ns();  // the rig's own time starts here
    set("");
    return true;
  }
  // While STARTING, the status message says what the rig waits for ("waiting for ...").
  void waiting_for(const std::string& what) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (state_locked() == hil::STATE_STARTING && message_ != what) set(what);
  }
  // Ends the run (once): FINISHED with exit status 0, else ERROR with the reason.
  void end(int exit_status, const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (machine_.ended()) return;
    machine_.apply(exit_status == 0 ? LifecycleEvent::kStopped : LifecycleEvent::kFailed);
    exit_status_ = exit_status;
    set(why);
  }
  // Waits (bounded) for a change after `seen` (a count of changes); returns the count now.
  std::uint64_t wait_change(std::uint64_t seen, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return changes_ != seen; });
    return changes_;
  }
  hil::LifecycleState state() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_locked();
  }
  bool ended() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return machine_.ended();
  }
  std::string message() const { return get(&Lifecycle::message_); }
  int exit_status() const { return get(&Lifecycle::exit_status_); }
  std::int64_t t0_ns() const { return get(&Lifecycle::t0_ns_); }

 private:
  // LifecyclePhase has the order of the IDL's LifecycleState (STATE_STARTING = 0 ... STATE_ERROR).
  hil::LifecycleState state_locked() const {
    return static_cast<hil::LifecycleState>(machine_.phase());
  }
  void set(const std::string& message) {
    message_ = message.substr(0, 511);  // ParticipantStatus.message is a string<512>
    ++changes_;
    changed_.notify_all();  // the heartbeat thread publishes it at once
  }
  template <class T>
  T get(T Lifecycle::*member) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return this->*member;
  }
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  hil::common::Lifecycle machine_;
  std::string message_;
  int exit_status_ = 0;
  std::int64_t t0_ns_ = 0;
  std::uint64_t changes_ = 0;
};

void sleep_until_ns(std::int64_t deadline_ns) {  // absolute: no drift from period to period
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000),
                    static_cast<long>(deadline_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR &&
         !hil::common::Shutdown::requested()) {
  }
}

class PlantRig {
 public:
  PlantRig(const hil::common::CommonOptions& common, const hdds::TransportExtras& extras,
           double config_timeout_s, std::shared_ptr<spdlog::logger> log)
      : domain_(common.domain_id),
        config_timeout_s_(config_timeout_s),
        log_(std::move(log)),
        // 1. The participant, from the project's transport profile (loopback unless told
        // otherwise): never from a default-constructed DomainParticipantQos (docs/transports.md).
        participant_(hdds::transport_from(common, extras), common.domain_id, kPlant) {
    log_->info("plant rig: domain {}, {}", domain_, hdds::describe(participant_.transport()));
    roles_.watch(kClock);
    roles_.watch(kActuator);
    // The clock's control ticks (every participant reads them). Created first: TICK_STEP 0 is
    // volatile, and a reader the clock's writer has not matched yet never sees it.
    control_ = participant_.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
        topics::kControl, hdds::per_step_qos(32),
        [this](const hil::ClockTick& tick, const hdds::SampleInfo& info) {
          // Only the run's clock (pinned with its configuration) controls the rig: a tick from
          // any other participant on the domain is not used (docs/topics.md).
          if (!roles_.is_holder(kClock, hdds::writer_prefix(info))) return;
          on_control(tick);
        });
    // Everyone's status: the rig watches the clock's heartbeat.
    statuses_ = participant_.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
        topics::kStatus, hdds::status_qos(),
        [this](const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
          on_status(s, info);
        });
    config_reader_ = participant_.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
        topics::kRunConfig, hdds::durable_qos());  // transient-local: a late joiner still gets it
    // 2. The heartbeat, on its own thread.
    status_writer_ =
        participant_.make_writer<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
            topics::kStatus, hdds::status_qos());
    char host[65] = {};
    gethostname(host, sizeof host - 1);
    status_.participant(kPlant);
    status_.host(host);
    status_.pid(static_cast<std::int32_t>(getpid()));
    status_.mode(hil::MODE_FREE_RUNNING);
    heartbeat_ = std::thread([this] { heartbeat(); });
  }
  ~PlantRig() { stop_heartbeat(); }  // before the participant: nothing writes to it afterwards
  PlantRig(const PlantRig&) = delete;
  PlantRig& operator=(const PlantRig&) = delete;

  int run() {
    if (accept_config() && wait_until_started()) run_periods();
    // 7. The safe state, whatever ended the run (stop, abort, lost clock, signal, a fault). The
    // actuator sends its safe-state command on its own way out, just after the stop: it is waited
    // for (at most 300 ms, while the actuator is still there) and applied first.
    if (io_) {
      const auto deadline = std::chrono::steady_clock::now() + 300ms;
      std::optional<double> safe_command;
      while (!safe_command && output_reader_.matched_count() > 0 &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(2ms);
        std::lock_guard<std::mutex> lock(elevator_mutex_);
        if (elevator_.safe) safe_command = elevator_.delta_rad;
      }
      if (safe_command) {
        log_->info("the actuator's safe-state command: {} rad", *safe_command);
        io_->write_elevator_rad(*safe_command);
      }
      io_->go_safe();
    }
    // The final state: published, then waited for (bounded) until its readers (the clock, the
    // recorder) acknowledged it, before the participant goes.
    stop_heartbeat();
    hil::common::exit_if_teardown_hangs(life_.exit_status());  // deleting DDS entities: bounded
    publish_status();
    status_writer_.wait_for_acknowledgments(500ms);
    if (life_.state() == hil::STATE_ERROR) log_->error("{}", life_.message());
    log_->info(
        "{} at period {} ({} periods missed, {} on a stale elevator), {} rejected samples: "
        "exit {}",
        life_.state() == hil::STATE_FINISHED ? "finished" : "ended", last_step_.load(),
        missed_.load(), stale_.load(), rejected_.load(), life_.exit_status());
    return life_.exit_status();
  }

 private:
  // 1. The run configuration (bounded wait), checked; the I/O opened for it. False: the run ended.
  bool accept_config() {
    hil::RunConfig config;
    bool have = false;
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds(std::llround(config_timeout_s_ * 1000));
    life_.waiting_for("waiting for the run configuration on " + std::string(topics::kRunConfig));
    while (!have && !interrupted()) {
      if (std::chrono::steady_clock::now() >= deadline) {
        life_.end(hil::common::kExitFailure,
                  fmt::format("no run configuration on {} within {:g} s on domain {} (is hil-run "
                              "or hil-clock running on domain {}?)",
                              topics::kRunConfig, config_timeout_s_, domain_, domain_));
        return false;
      }
      config_reader_.wait_for_data(50ms);
      // The latest one of the one live clock counts; a second clock on the domain refuses the
      // run (two runs on one domain id), anyone else's configuration is not used.
      const std::string conflict = roles_.conflict(kClock, 0, monotonic_ns());
      if (!conflict.empty()) {
        life_.end(hil::common::kExitFailure,
                  "refusing the run: " + conflict + " on domain " + std::to_string(domain_));
        return false;
      }
      hil::RunConfig sample;
      hdds::SampleInfo info;
      while (config_reader_.take_next(sample, &info)) {
        const auto prefix = hdds::writer_prefix(info);
        if (pending_.count(prefix) != 0 || pending_.size() < 8)
          pending_[prefix] = sample;  // bounded
      }
      if (const auto clock = roles_.holder(kClock, 0, monotonic_ns())) {
        const auto it = pending_.find(clock->prefix);
        if (it != pending_.end() && roles_.pin(kClock, 0, monotonic_ns())) {
          config = it->second;
          have = true;
        }
      }
    }
    if (!have) return false;
    log_->info("run {}: scenario {}, {} steps of {} ns", config.run_id(),
               config.scenario_name().to_string(), config.steps(), config.dt_ns());
    bool listed = false;
    for (const auto& name : config.free_running()) listed = listed || name.to_string() == kPlant;
    std::string refusal;
    if (config.mode() != hil::CLOCK_MODE_REALTIME) {
      refusal =
          "it is in lockstep mode: a free-running rig needs a real-time run (--mode realtime)";
    } else if (!listed) {
      refusal = "RunConfig.free_running does not list plant (hil-run --free-running plant)";
    } else if (config.dt_ns() <= 0) {
      refusal = "dt_ns " + std::to_string(config.dt_ns()) + " is not positive";
    } else {
      try {
        io_ = rig::make_rig_io(config);
      } catch (const std::exception& e) {
        refusal = std::string("the rig's I/O: ") + e.what();
      }
    }
    if (!refusal.empty()) {  // status ERROR with the reason, run_id 0: the run was never accepted
      life_.end(hil::common::kExitUsage,
                "refusing run " + std::to_string(config.run_id()) + ": " + refusal);
      return false;
    }
    config_ = config;
    life_.on(LifecycleEvent::kConfigured);
    config_dt_ns_.store(config.dt_ns());
    clock_seen_ns_.store(monotonic_ns());  // the clock just spoke: the watch starts now
    run_id_.store(config.run_id());
    return true;
  }

  // 3. The run's endpoints; STARTING until they are matched, then READY, until TICK_STEP 0. No
  // timeout of its own: the clock ends a wait that lasts too long (TICK_STOP, its
  // --wait-timeout-s), and a lost clock ends it after 500 ms.
  bool wait_until_started() {
    state_writer_ = participant_.make_writer<hil::PlantState, hil::PlantStatePubSubType>(
        topics::kPlantState, hdds::per_step_qos(kDataDepth));
    output_reader_ = participant_.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        topics::kActuatorOutput, hdds::per_step_qos(kDataDepth),
        [this](const hil::ActuatorOutput& out, const hdds::SampleInfo& info) {
          on_output(out, info);
        });
    std::uint64_t seen = 0;
    while (!life_.ended() && !interrupted() && life_.state() != hil::STATE_RUNNING &&
           life_.state() != hil::STATE_PAUSED) {
      // A consumer is a RELIABLE reader: a best-effort observer (hil-monitor) does not count.
      const bool consumer = state_writer_.matched_reliable_count() >= 1;
      // The run's actuator: matched, and known from its status (pinned: only its samples count).
      const bool actuator = output_reader_.matched_count() >= 1 &&
                            roles_.pin(kActuator, run_id_.load(), monotonic_ns());
      if (consumer && actuator) {
        if (life_.on(LifecycleEvent::kPeersMatched)) log_->info("ready: endpoints matched");
      } else {
        life_.waiting_for(std::string("waiting for ") +
                          (consumer ? "" : "a reliable reader of hil/plant/state") +
                          (consumer || actuator ? "" : " and ") +
                          (actuator ? "" : "a writer of hil/actuator/output"));
      }
      // The clock says RUNNING about 1 ms before its tick 0; 100 ms later the tick was lost.
      const std::int64_t running_since = clock_running_ns_.load();
      if (running_since != 0 && monotonic_ns() - running_since > 100'000'000 &&
          life_.on(LifecycleEvent::kStarted)) {
        log_->warn("the clock has run for 100 ms, but its tick 0 never came: running");
      }
      seen = life_.wait_change(seen, 10ms);
    }
    return !life_.ended();
  }

  // 4. The periods: n at t0 + n dt of CLOCK_MONOTONIC (absolute deadlines), until the run ends.
  void run_periods() {
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);  // wake at the deadline, not 50 us later
    log_->info("running: one period every {} ns", config_.dt_ns());
    const hil::common::protocol::PeriodClock clock{life_.t0_ns(), config_.dt_ns()};
    for (std::uint64_t n = 0; !life_.ended() && !interrupted();) {
      sleep_until_ns(clock.deadline(n));
      if (life_.ended() || interrupted()) break;
      if (life_.state() == hil::STATE_RUNNING && !period(n)) break;  // PAUSED: nothing is sent
      // Deadlines already missed are skipped and counted, so n dt stays the rig's time since t0.
      const auto next = clock.after(n, monotonic_ns());
      missed_.fetch_add(next.missed);
      n = next.n;
    }
  }

  bool period(std::uint64_t n) {
    // 4a. The latest elevator (on_output keeps it), and its age: held however old it is.
    Elevator e;
    {
      std::lock_guard<std::mutex> lock(elevator_mutex_);
      e = elevator_;
    }
    if (e.arrival_ns != 0) {  // from the first output on
      const std::int64_t age_ns = monotonic_ns() - e.arrival_ns;
      input_age_.add(age_ns);
      if (age_ns > kStaleAfterPeriods * config_.dt_ns()) stale_.fetch_add(1);
    }
    // 4b. The I/O: the elevator out (none before the first output arrives), the state in.
    if (e.have) io_->write_elevator_rad(e.delta_rad);
    const rig::RigState x = io_->read_state();
    if (!std::isfinite(x.gamma_rad) || !std::isfinite(x.theta_rad) || !std::isfinite(x.q_radps) ||
        std::fabs(x.gamma_rad) > kMaxAngleRad || std::fabs(x.theta_rad) > kMaxAngleRad) {
      life_.end(hil::common::kExitFailure,  // its consumers would reject it: say so, and stop
                fmt::format("the rig's state at period {} is not finite or beyond 90 deg: gamma "
                            "{} rad, theta {} rad, q {} rad/s",
                            n, x.gamma_rad, x.theta_rad, x.q_radps));
      return false;
    }
    // 4c. PlantState n, its fields from the testbench's table (alpha = theta - gamma). d_w and d_n
    // are disturbance TRUTH fields (for the record) that a real rig cannot know: the contract is
    // that a rig sends 0.0 for them, never NaN (the recorder rejects a sample with any non-finite
    // field; the controller checks gamma, theta and q only).
    hil::PlantState s;
    s.stamp().run_id(config_.run_id());
    s.stamp().step(n);
    s.stamp().t_ns(static_cast<std::int64_t>(n) * config_.dt_ns());
    hil::common::set_plant_state_fields(
        s, hil::common::plant_state_values({x.gamma_rad, x.theta_rad, x.q_radps}, 0.0, 0.0));
    state_writer_.write(s);
    last_step_.store(n);
    return true;
  }

  // hil/actuator/output (listener thread): every sample is checked, a rejected one is counted and
  // logged with its writer; the latest good one is kept for the next period.
  void on_output(const hil::ActuatorOutput& out, const hdds::SampleInfo& info) {
    if (!roles_.is_holder(kActuator,
                          hdds::writer_prefix(info))) {  // not the run's actuator: never used
      reject(info, hil::common::RejectReason::kForeignWriter, "not the run's actuator");
      return;
    }
    const double d = out.delta_rad();
    const bool safe_command = (out.status() & kSafeStateBit) != 0;
    std::lock_guard<std::mutex> lock(elevator_mutex_);  // never held across a DDS write
    std::string why;
    if (out.stamp().run_id() != run_id_.load()) {
      why = "run " + std::to_string(out.stamp().run_id()) + ", expected " +
            std::to_string(run_id_.load());
    } else if (!std::isfinite(d) || std::fabs(d) > kMaxAngleRad) {
      why = "delta_rad " + std::to_string(d) + " is not finite or beyond 90 deg";
    } else if (!safe_command && elevator_.step && out.stamp().step() <= *elevator_.step) {
      why = "step " + std::to_string(out.stamp().step()) + " is not newer than " +
            std::to_string(*elevator_.step);
    }
    if (!why.empty()) {
      reject(info, hil::common::RejectReason::kValue, why);
      return;
    }
    elevator_.delta_rad = d;  // a safe-state command is applied too, but it is not a step's sample
    elevator_.have = true;
    elevator_.safe = safe_command;
    if (!safe_command) {
      elevator_.step = out.stamp().step();
      elevator_.arrival_ns = monotonic_ns();
    }
  }

  // hil/clock/control (listener thread): ticks of other runs are ignored.
  void on_control(const hil::ClockTick& tick) {
    const std::uint64_t run = run_id_.load();
    if (run == 0 || tick.stamp().run_id() != run) return;
    if (tick.kind() == hil::TICK_STEP && tick.stamp().step() == 0 &&
        life_.on(LifecycleEvent::kStarted)) {
      log_->info("tick 0: running");
    }
    if (tick.kind() == hil::TICK_PAUSE && life_.on(LifecycleEvent::kPaused)) log_->info("paused");
    if (tick.kind() == hil::TICK_RESUME && life_.on(LifecycleEvent::kResumed))
      log_->info("resumed");
    if (tick.kind() == hil::TICK_STOP && tick.abort()) {
      life_.end(hil::common::kExitFailure, "the clock aborted the run");
    } else if (tick.kind() == hil::TICK_STOP) {
      life_.end(hil::common::kExitOk, "");
    }
  }

  // A rejected sample: counted; logged in full once per writer and reason (a flood costs a
  // counter, not a line).
  void reject(const hdds::SampleInfo& info, hil::common::RejectReason reason,
              const std::string& why) {
    rejected_.fetch_add(1);
    if (!rejections_.count(topics::kActuatorOutput, hdds::writer_guid_bytes(info), reason)) return;
    log_->warn("rejected {} sample from writer {}: {} ({}; further ones only counted)",
               topics::kActuatorOutput, hdds::writer_guid(info), why,
               hil::common::to_string(reason));
  }

  // 5. hil/participant/status (listener thread): the clock's heartbeat. Belt and braces: if
  // TICK_STEP 0 was lost after all, the clock's own status (RUNNING, this run) starts the rig.
  void on_status(const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
    // Who is who: a status names its participant's role (the clock, the actuator).
    roles_.observe(s.participant().to_string(), hdds::writer_prefix(info), s.pid(),
                   s.host().to_string(), s.run_id(),
                   s.state() == hil::STATE_FINISHED || s.state() == hil::STATE_ERROR,
                   monotonic_ns());
    if (s.participant().to_string() != kClock) return;
    if (!roles_.may_be(kClock, hdds::writer_prefix(info))) return;
    clock_seen_ns_.store(monotonic_ns());
    const std::uint64_t run = run_id_.load();
    if (run != 0 && s.run_id() == run && s.state() == hil::STATE_RUNNING) {
      std::int64_t never = 0;
      clock_running_ns_.compare_exchange_strong(never, monotonic_ns());
    }
  }

  // 2. Every 100 ms, and at once on a change of state; and 5. the clock watch: once configured,
  // 500 ms without the clock's heartbeat ends the run.
  void heartbeat() {
    std::uint64_t seen = ~0ull;
    auto next = std::chrono::steady_clock::now();
    while (!stop_.load()) {
      const std::uint64_t changes = life_.wait_change(seen, 10ms);
      if (changes != seen || std::chrono::steady_clock::now() >= next) {
        seen = changes;
        publish_status();
        next = std::chrono::steady_clock::now() + 100ms;
      }
      const std::string lost = hil::common::protocol::clock_lost(
          clock_seen_ns_.load(), monotonic_ns(), 500'000'000, run_id_.load() != 0);
      if (!lost.empty()) life_.end(hil::common::kExitFailure, lost);
    }
  }

  void publish_status() {  // the heartbeat thread, then (after it stopped) the main thread
    status_.run_id(run_id_.load());
    status_.state(life_.state());
    status_.message(life_.message());
    status_.last_step(last_step_.load());
    status_.overruns(missed_.load());  // a free-running rig: its own missed periods
    status_.rejected_samples(rejected_.load());
    status_.stale_inputs(stale_.load());
    status_.input_max_age_ns(kStaleAfterPeriods * config_dt_ns_.load());
    const hil::common::TimingStats age = input_age_.stats();  // how old the elevator was, at use
    status_.input_age().count(age.count);
    status_.input_age().p50_ns(age.p50_ns);
    status_.input_age().p99_ns(age.p99_ns);
    status_.input_age().max_ns(age.max_ns);
    for (std::size_t i = 0; i < age.coarse.size(); ++i)
      status_.input_age().histogram()[i] = age.coarse[i];
    status_.heartbeat(status_.heartbeat() + 1);
    status_.wall_time_ns(monotonic_ns());
    status_writer_.write(status_);
  }

  void stop_heartbeat() {
    stop_.store(true);
    if (heartbeat_.joinable()) heartbeat_.join();
  }

  // 6. SIGINT/SIGTERM (hil::common::Shutdown sets a flag; the loops poll it).
  bool interrupted() {
    if (!hil::common::Shutdown::requested()) return false;
    life_.end(hil::common::kExitInterrupted,
              "interrupted by signal " + std::to_string(hil::common::Shutdown::signal_number()));
    return true;
  }

  const int domain_;
  const double config_timeout_s_;
  std::shared_ptr<spdlog::logger> log_;
  // Used by the listeners: declared before the participant, so they outlive its entities.
  Lifecycle life_;
  std::atomic<std::uint64_t> run_id_{0}, last_step_{0}, missed_{0}, rejected_{0}, stale_{0};
  std::atomic<std::int64_t> config_dt_ns_{0};
  hil::common::SharedDurationHistogram input_age_;
  struct Elevator {
    double delta_rad = 0.0;
    bool have = false;
    bool safe = false;                  // it is the actuator's safe-state command
    std::optional<std::uint64_t> step;  // of the last step's sample
    std::int64_t arrival_ns = 0;        // CLOCK_MONOTONIC when it arrived
  };
  std::mutex elevator_mutex_;
  Elevator elevator_;
  std::atomic<std::int64_t> clock_seen_ns_{0};     // CLOCK_MONOTONIC of the clock's last heartbeat
  std::atomic<std::int64_t> clock_running_ns_{0};  // when its status first said RUNNING, this run
  hil::common::RoleBook roles_{500'000'000};  // who holds the roles the rig hears (clock, actuator)
  hil::common::RejectionLog rejections_;
  std::map<hil::common::GuidPrefix, hil::RunConfig> pending_;  // configurations by writer
  hdds::Participant participant_;  // owns every entity: deleted last, no /dev/shm files left
  hdds::Reader<hil::ClockTick, hil::ClockTickPubSubType> control_;
  hdds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> statuses_;
  hdds::Reader<hil::RunConfig, hil::RunConfigPubSubType> config_reader_;
  hdds::Writer<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_writer_;
  hdds::Writer<hil::PlantState, hil::PlantStatePubSubType> state_writer_;
  hdds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_reader_;
  hil::ParticipantStatus status_;
  std::atomic<bool> stop_{false};
  std::thread heartbeat_;
  hil::RunConfig config_;  // the period loop's own (main thread only), as io_
  std::unique_ptr<rig::RigIo> io_;
};

}  // namespace

int main(int argc, char** argv) {
  hil::common::CommonOptions common;  // --domain --transport --interface --discovery-server --log-*
  hdds::TransportExtras extras;       // --peer --no-shm
  double config_timeout_s = 15.0;
  CLI::App app{"hil-rig-adapter-template: a free-running plant rig (template; simulated aircraft)"};
  hil::common::add_common_options(app, common, hil::common::kDdsOptions | hil::common::kLogOptions);
  hdds::add_transport_extra_options(app, extras);
  app.add_option("--config-timeout-s", config_timeout_s, "wait this long for hil/run/config")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  auto log = hil::common::make_logger("plant-rig", common.log_level, common.log_file);
  hil::common::Shutdown::install();
  try {
    PlantRig rig(common, extras, config_timeout_s, log);
    return rig.run();
  } catch (const std::exception& e) {  // e.g. a bad --interface: the transport profile names it
    log->error("{}", e.what());
    return hil::common::kExitFailure;
  }
}
