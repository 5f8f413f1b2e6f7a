// The participant's runtime on Cyclone DDS (runtime.hpp): the Cyclone binding only. Each decision
// of the protocol is taken by hil_protocol (stamp verdicts, ack_due, clock_lost) or hil_process
// (Lifecycle, RoleBook, RejectionLog); what is written here is how the C API carries it.
#include "hil/cyclone/runtime.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <spdlog/fmt/fmt.h>

#include <dds/version.h>

#include "hil/common/names.hpp"
#include "hil/common/protocol/watchdog.hpp"
#include "hil_c/ParticipantStatus.h"
#include "hil_c/StepAck.h"

namespace hil::cyclone {
namespace {

using common::LifecycleEvent;
using common::LifecyclePhase;
namespace names = common::names;
namespace topics = common::topics;
namespace protocol = common::protocol;

// The IDL's states (hil_c/ParticipantStatus.h) by LifecyclePhase's values: the phase is sent as is.
static_assert(static_cast<int>(hil_STATE_STARTING) == static_cast<int>(LifecyclePhase::kStarting) &&
                  static_cast<int>(hil_STATE_READY) == static_cast<int>(LifecyclePhase::kReady) &&
                  static_cast<int>(hil_STATE_RUNNING) ==
                      static_cast<int>(LifecyclePhase::kRunning) &&
                  static_cast<int>(hil_STATE_PAUSED) == static_cast<int>(LifecyclePhase::kPaused) &&
                  static_cast<int>(hil_STATE_FINISHED) ==
                      static_cast<int>(LifecyclePhase::kFinished) &&
                  static_cast<int>(hil_STATE_ERROR) == static_cast<int>(LifecyclePhase::kError),
              "hil_LifecycleState follows LifecyclePhase's order");
hil_LifecycleState to_idl(LifecyclePhase phase) {
  return static_cast<hil_LifecycleState>(static_cast<int>(phase));
}

std::vector<std::string> copy_names(const dds_sequence_string32& seq) {
  std::vector<std::string> out;
  for (std::uint32_t i = 0; i < seq._length; ++i) out.emplace_back(seq._buffer[i]);
  return out;
}

RunConfigCopy copy_config(const hil_RunConfig& c) {
  RunConfigCopy copy;
  copy.run_id = c.run_id;
  copy.scenario_name = c.scenario_name;
  copy.scenario_digest = c.scenario_digest;
  copy.scenario_toml = c.scenario_toml != nullptr ? c.scenario_toml : "";
  copy.dt_ns = c.dt_ns;
  copy.steps = c.steps;
  copy.mode = c.mode;
  copy.required = copy_names(c.required);
  copy.acknowledging = copy_names(c.acknowledging);
  copy.free_running = copy_names(c.free_running);
  copy.grant_window = c.grant_window;
  return copy;
}

}  // namespace

bool listed(const std::vector<std::string>& names, const std::string& who) {
  return std::find(names.begin(), names.end(), who) != names.end();
}

Runtime::Runtime(const char* name, const PlantOptions& options, std::shared_ptr<spdlog::logger> log)
    : name_(name),
      options_(options),
      log_(std::move(log)),
      host_(host_name()),
      roles_(std::chrono::duration_cast<std::chrono::nanoseconds>(options.peer_lost).count()) {
  roles_.watch(names::kClock);
}

Runtime::~Runtime() {
  // Entities first (their callbacks are none: everything is polled), then the domain.
  domain_.reset();
}

void Runtime::watch_role(const char* role) {
  roles_.watch(role);
}

// --- participant, event loop, status -----------------------------------------------------------

void Runtime::start() {
  log_->info("{}: domain {}, Cyclone DDS {} UDPv4 on {} only, no multicast, peers {}", name_,
             options_.domain_id, DDS_VERSION, options_.network.interface_address, peers_text());
  if (const char* delay = std::getenv("HIL_FAULT_PUMP_DELAY_MS"); delay != nullptr) {
    pump_delay_ms_ = std::clamp(std::strtol(delay, nullptr, 10), 0L, 1000L);  // bounded
    log_->warn("fault hook HIL_FAULT_PUMP_DELAY_MS: {} ms away after every wake", pump_delay_ms_);
  }
  domain_ = std::make_unique<Domain>(options_.domain_id, options_.network, name_);
  log_->debug("Cyclone configuration: {}", domain_->config());
  ack_writer_ = domain_->writer(hil_StepAck_desc, topics::kAck, per_step_qos(32));
  config_reader_ = domain_->reader(hil_RunConfig_desc, topics::kRunConfig, durable_qos());
  status_reader_ = domain_->reader(hil_ParticipantStatus_desc, topics::kStatus, status_qos());
  control_reader_ = domain_->reader(hil_ClockTick_desc, topics::kControl, per_step_qos(32));
  status_writer_ = domain_->writer(hil_ParticipantStatus_desc, topics::kStatus, status_qos());
  waitset_ = checked(dds_create_waitset(domain_->participant()), "waitset");
  config_condition_ = attach_condition(config_reader_);
  attach_condition(status_reader_);
  attach_condition(control_reader_);
  log_->debug("state {}", common::to_string(lifecycle_.phase()));
  publish_status();  // the first status sample (STARTING, run id 0); the heartbeat follows
}

std::string Runtime::peers_text() const {
  std::string out = options_.network.interface_address;
  for (const auto& p : options_.network.peers) out += " " + p;
  return out;
}

dds_entity_t Runtime::attach_condition(dds_entity_t reader) {
  const dds_entity_t condition =
      checked(dds_create_readcondition(reader, DDS_ANY_STATE), "read condition");
  checked(dds_waitset_attach(waitset_, condition, reader), "waitset attach");
  return condition;
}

void Runtime::attach(dds_entity_t reader, std::function<void()> take) {
  attach_condition(reader);
  takes_.push_back(std::move(take));
}

void Runtime::pump() {
  const std::int64_t now = monotonic_ns();
  std::int64_t wait_ns = std::min<std::int64_t>(next_heartbeat_ns_ - now, 10000000);
  if (wait_ns < 0) wait_ns = 0;
  dds_waitset_wait(waitset_, nullptr, 0, wait_ns);
  if (pump_delay_ms_ > 0) {
    // Fault hook: this thread away after every wake (a loaded machine), while samples pile up
    // in the readers' histories (qos.hpp).
    std::this_thread::sleep_for(std::chrono::milliseconds(pump_delay_ms_));
  }
  take_status();
  take_control();
  for (const auto& take : takes_) take();
  check_clock_alive();
  check_clock_conflict();
  if (monotonic_ns() >= next_heartbeat_ns_) publish_status();
  log_rejections();
}

void Runtime::take_status() {
  take_each<hil_ParticipantStatus>(
      status_reader_, [this](const hil_ParticipantStatus& s, const dds_sample_info_t& info) {
        const auto writer = writer_of(status_reader_, info.publication_handle);
        if (!writer) return;
        const common::GuidPrefix prefix = prefix_of(*writer);
        roles_.observe(s.participant, prefix, s.pid, s.host, s.run_id,
                       s.state == hil_STATE_FINISHED || s.state == hil_STATE_ERROR, monotonic_ns());
        if (std::strcmp(s.participant, names::kClock) != 0) return;
        // Once the run's clock is pinned, only its heartbeat counts (docs/topics.md).
        if (!roles_.may_be(names::kClock, prefix)) return;
        clock_seen_ns_ = monotonic_ns();
      });
}

void Runtime::take_control() {
  take_each<hil_ClockTick>(
      control_reader_,
      [this](const hil_ClockTick& tick, const dds_sample_info_t& info) { on_tick(tick, info); });
}

bool Runtime::wait_until(const std::function<bool()>& condition,
                         std::chrono::milliseconds timeout) {
  const std::int64_t deadline = monotonic_ns() + std::chrono::nanoseconds(timeout).count();
  while (!condition()) {
    if (ended_ || shutdown_requested() || monotonic_ns() >= deadline) return false;
    pump();
  }
  return true;
}

int Runtime::wait_for_end() {
  while (!ended_) {
    pump();
    if (!ended_ && shutdown_requested()) {
      end(kExitInterrupted, "interrupted by signal " + std::to_string(shutdown_signal()));
    }
  }
  return exit_code_;
}

void Runtime::publish_status() {
  hil_ParticipantStatus s;
  std::memset(&s, 0, sizeof s);  // every field this participant does not fill is zero (timing)
  s.run_id = config_.run_id;
  copy_bounded(s.participant, name_);
  copy_bounded(s.host, host_);
  s.pid = static_cast<std::int32_t>(getpid());
  s.state = to_idl(lifecycle_.phase());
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

void Runtime::publish_final_status() {
  if (status_writer_ <= 0) return;
  publish_status();
  // The final state (FINISHED, or ERROR with its reason) must reach the clock before the
  // participant goes.
  dds_wait_for_acks(status_writer_, DDS_MSECS(500));
}

// --- lifecycle --------------------------------------------------------------------------------

void Runtime::apply(LifecycleEvent event, const std::string& message) {
  const common::Lifecycle::Transition t = lifecycle_.apply(event);
  if (!t.legal) {
    log_->debug("lifecycle: {} ignored in state {}", common::to_string(event),
                common::to_string(t.from));
    return;
  }
  const std::string bounded = message.substr(0, 511);  // ParticipantStatus.message: string<512>
  if (!t.changed() && (message.empty() || bounded == message_)) return;
  message_ = bounded;
  log_->debug("state {}{}", common::to_string(t.to), message.empty() ? "" : ": " + message);
  if (status_writer_ > 0) publish_status();
}

void Runtime::end(int exit_code, const std::string& reason) {
  if (ended_) return;
  ended_ = true;
  exit_code_ = exit_code;
  if (exit_code == kExitOk) {
    apply(LifecycleEvent::kStopped);
  } else {
    apply(LifecycleEvent::kFailed, reason);
    if (!reason.empty()) log_->error("{}", reason);
  }
}

void Runtime::check_clock_alive() {
  if (ended_) return;
  const std::string lost = protocol::clock_lost(
      clock_seen_ns_, monotonic_ns(),
      std::chrono::duration_cast<std::chrono::nanoseconds>(options_.peer_lost).count(),
      lifecycle_.configured() && !lifecycle_.ended());
  if (!lost.empty()) fail(lost);
}

std::string Runtime::two_clocks(const std::string& conflict) const {
  return conflict + " on domain " + std::to_string(options_.domain_id) +
         " (two runs on one domain id? give each run its own --domain)";
}

void Runtime::check_clock_conflict() {
  if (ended_ || config_.run_id == 0) return;
  const std::string conflict = roles_.conflict(names::kClock, 0, monotonic_ns());
  if (!conflict.empty()) fail(two_clocks(conflict));
}

// --- samples: writers, stamps, rejections -----------------------------------------------------

std::optional<common::RejectionLog::Writer> Runtime::writer_of(dds_entity_t reader,
                                                               dds_instance_handle_t handle) {
  // Cached per publication handle: the lookup allocates.
  if (const auto it = writers_.find(handle); it != writers_.end()) return it->second;
  dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader, handle);
  if (endpoint == nullptr) return std::nullopt;
  common::RejectionLog::Writer guid{};
  std::memcpy(guid.data(), endpoint->key.v, guid.size());
  dds_builtintopic_free_endpoint(endpoint);
  if (writers_.size() < 4096) writers_.emplace(handle, guid);
  return guid;
}

common::GuidPrefix Runtime::prefix_of(const common::RejectionLog::Writer& guid) {
  common::GuidPrefix prefix{};
  std::memcpy(prefix.data(), guid.data(), prefix.size());
  return prefix;
}

bool Runtime::accept_writer(const char* topic, dds_entity_t reader, const dds_sample_info_t& info) {
  const char* role = topics::writer_role(topic);
  if (role == nullptr) return true;
  const auto writer = writer_of(reader, info.publication_handle);
  if (writer && roles_.is_holder(role, prefix_of(*writer))) return true;
  reject(topic, reader, info, common::RejectReason::kForeignWriter,
         "not a writer of this run's " + std::string(role) + ": its samples are not used");
  return false;
}

bool Runtime::judge_stamp(const protocol::StampVerdict& verdict, const char* topic,
                          dds_entity_t reader, const dds_sample_info_t& info) {
  if (verdict.ok()) return true;
  reject(topic, reader, info, verdict.reason(), verdict.why());
  return false;
}

void Runtime::reject(const char* topic, dds_entity_t reader, const dds_sample_info_t& info,
                     common::RejectReason reason, const std::string& why) {
  const auto writer = writer_of(reader, info.publication_handle);
  if (!rejections_.count(topic, writer.value_or(common::RejectionLog::Writer{}), reason)) return;
  log_->warn(
      "rejected {} sample from writer {}: {} ({}; more of this kind are counted in the "
      "once-a-second summary)",
      topic, writer_guid(reader, info.publication_handle), why, common::to_string(reason));
}

void Runtime::log_rejections() {  // at most once a second (RejectionLog::take_summary)
  if (const std::string summary = rejections_.take_summary(monotonic_ns()); !summary.empty()) {
    log_->warn("{}", summary);
  }
}

bool Runtime::pin_role(const char* role) {
  return roles_.pin(role, config_.run_id, monotonic_ns());
}

// --- the run: configuration, ticks, acks ------------------------------------------------------

std::optional<RunConfigCopy> Runtime::take_config_of_clock() {
  take_each<hil_RunConfig>(
      config_reader_, [&](const hil_RunConfig& c, const dds_sample_info_t& info) {
        const auto writer = writer_of(config_reader_, info.publication_handle);
        if (!writer) return;
        const common::GuidPrefix prefix = prefix_of(*writer);
        if (pending_configs_.count(prefix) != 0 || pending_configs_.size() < 8) {
          pending_configs_[prefix] = {copy_config(c), *writer};
        }
      });
  const auto clock = roles_.holder(names::kClock, 0, monotonic_ns());
  if (!clock) return std::nullopt;
  std::optional<RunConfigCopy> config;
  for (auto it = pending_configs_.begin(); it != pending_configs_.end();) {
    if (it->first == clock->prefix) {
      config = it->second.first;
      ++it;
    } else {
      if (rejections_.count(topics::kRunConfig, it->second.second,
                            common::RejectReason::kForeignWriter)) {
        log_->warn("rejected {} sample from participant {}: not the clock ({})", topics::kRunConfig,
                   common::to_string(it->first), clock->describe());
      }
      it = pending_configs_.erase(it);
    }
  }
  if (config && !roles_.pin(names::kClock, 0, monotonic_ns())) config.reset();
  return config;
}

common::Scenario Runtime::checked_scenario(const RunConfigCopy& config) {
  common::Scenario run_scenario;
  try {
    run_scenario = common::parse_scenario(config.scenario_toml,
                                          "run configuration " + std::to_string(config.run_id));
  } catch (const common::ScenarioError& e) {
    refuse(std::string("the run configuration's scenario is invalid: ") + e.what());
  }
  if (common::scenario_digest(run_scenario) != config.scenario_digest) {
    refuse("the run configuration's digest does not match its scenario text");
  }
  if (config.dt_ns != run_scenario.dt_ns() || config.steps != run_scenario.steps()) {
    refuse("the run configuration's dt_ns " + std::to_string(config.dt_ns) + " / steps " +
           std::to_string(config.steps) + " do not match its scenario's");
  }
  if (!options_.scenario.empty()) {
    const common::Scenario mine = common::load_scenario(options_.scenario);  // exit 2 if bad
    if (common::scenario_digest(mine) != config.scenario_digest) {
      refuse("refusing run " + std::to_string(config.run_id) + ": its scenario differs from " +
             options_.scenario + ": " +
             common::describe_scenario_difference(common::to_toml(mine), config.scenario_toml));
    }
  }
  return run_scenario;
}

const common::Scenario& Runtime::accept_run_config() {
  const std::int64_t deadline =
      monotonic_ns() + static_cast<std::int64_t>(options_.config_timeout_s * 1e9);
  std::int64_t next_notice = monotonic_ns() + 2000000000LL;
  std::optional<RunConfigCopy> config;
  while (!config) {
    if (shutdown_requested())
      throw std::runtime_error("interrupted while waiting for the run configuration");
    const std::int64_t now = monotonic_ns();
    if (now >= deadline) {
      throw std::runtime_error("no run configuration on " + std::string(topics::kRunConfig) +
                               " within " + fmt::format("{:g}", options_.config_timeout_s) +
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
    if (const std::string conflict = roles_.conflict(names::kClock, 0, monotonic_ns());
        !conflict.empty()) {
      throw std::runtime_error("refusing the run: " + two_clocks(conflict));
    }
    config = take_config_of_clock();
  }
  // The configuration is taken once: later samples (another run) are not this process's.
  dds_waitset_detach(waitset_, config_condition_);

  scenario_ = checked_scenario(*config);
  config_ = std::move(*config);
  acknowledging_ = listed(config_.acknowledging, name_);
  realtime_ = config_.mode == hil_CLOCK_MODE_REALTIME;
  apply(LifecycleEvent::kConfigured);
  log_->info("run {}: scenario {} ({}), {} steps of {} ns", config_.run_id, config_.scenario_name,
             config_.scenario_digest, config_.steps, config_.dt_ns);
  if (config_.mode != hil_CLOCK_MODE_LOCKSTEP) {
    log_->warn("run {}: clock mode {} (this plant steps on actuator outputs either way)",
               config_.run_id, static_cast<int>(config_.mode));
  }
  return scenario_;
}

void Runtime::refuse(const std::string& message) {
  apply(LifecycleEvent::kFailed, message);
  // The refusal must reach the clock before this participant goes (bounded).
  dds_wait_for_acks(status_writer_, DDS_MSECS(500));
  throw RunRefused(message);
}

void Runtime::on_tick(const hil_ClockTick& tick, const dds_sample_info_t& info) {
  if (config_.run_id == 0) return;  // no run yet: no clock pinned, nothing to judge by
  if (!accept_writer(topics::kControl, control_reader_, info)) return;
  if (tick.stamp.run_id != config_.run_id) {
    judge_stamp(protocol::StampVerdict::other_run(tick.stamp.run_id, config_.run_id),
                topics::kControl, control_reader_, info);
    return;
  }
  switch (tick.kind) {
    case hil_TICK_STEP:
      latest_grant_ = std::max(latest_grant_, tick.stamp.step);
      if (tick.stamp.step == 0) apply(LifecycleEvent::kStarted);
      if (on_tick_) on_tick_(tick.stamp.step);
      break;
    case hil_TICK_PAUSE:
      apply(LifecycleEvent::kPaused);
      break;
    case hil_TICK_RESUME:
      apply(LifecycleEvent::kResumed);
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

void Runtime::ack(std::uint64_t step, std::int64_t compute_ns, bool ok) {
  last_step_ = step;
  if (!acknowledging_) return;
  if (!protocol::ack_due(step, ok, config_.grant_window, realtime_, latest_grant_)) return;
  hil_StepAck a;
  std::memset(&a, 0, sizeof a);
  a.stamp.run_id = config_.run_id;
  a.stamp.step = step;
  a.stamp.t_ns = static_cast<std::int64_t>(step) * config_.dt_ns;
  copy_bounded(a.participant, name_);
  a.compute_ns = compute_ns;
  a.ok = ok;
  const dds_return_t rc = dds_write(ack_writer_, &a);
  if (rc < 0) fail("StepAck " + std::to_string(step) + ": write failed: " + dds_strretcode(rc));
}

}  // namespace hil::cyclone
