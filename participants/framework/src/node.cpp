// The node runtime (node.hpp): the configuration handshake, the peers, the lifecycle, the ticks,
// the acknowledgements and the end of a run. Its status side is node_status.cpp, its free-running
// side node_free_running.cpp.
#include "hil/framework/node.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include <spdlog/spdlog.h>

#include "hil/common/dds/transport.hpp"

namespace hil::common {

NodeRuntime::NodeRuntime(std::string name, const NodeOptions& options,
                         std::shared_ptr<spdlog::logger> log, NodeTiming timing)
    : name_(std::move(name)),
      options_(options),
      timing_(timing),
      log_(std::move(log)),
      roles_(std::chrono::duration_cast<std::chrono::nanoseconds>(timing.peer_lost).count()) {
  for (const char* role :
       {names::kClock, names::kPlant, names::kActuator, names::kController, names::kRecorder}) {
    roles_.watch(role);
  }
  const dds::TransportOptions transport =
      dds::transport_from(options.common, options.transport_extras);
  log_->info("{}: domain {}, {}", name_, options.common.domain_id, dds::describe(transport));
  participant_ = std::make_unique<dds::Participant>(transport, options.common.domain_id, name_);
  auto& p = *participant_;
  ack_writer_ =
      p.make_writer<hil::StepAck, hil::StepAckPubSubType>(topics::kAck, dds::per_step_qos(32));
  config_reader_ = p.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(topics::kRunConfig,
                                                                           dds::durable_qos());
  status_reader_ = p.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
      topics::kStatus, dds::status_qos(),
      [this](const hil::ParticipantStatus& status, const dds::SampleInfo& info) {
        const std::string who = status.participant().to_string();
        const GuidPrefix prefix = dds::writer_prefix(info);
        const std::int64_t now = monotonic_ns();
        roles_.observe(who, prefix, status.pid(), status.host().to_string(), status.run_id(),
                       status.state() == hil::STATE_FINISHED || status.state() == hil::STATE_ERROR,
                       now);
        if (who != names::kClock) return;
        // Once the run's clock is pinned (its configuration taken), only its heartbeat counts: a
        // status that says "clock" from another participant keeps nothing alive.
        if (!roles_.may_be(names::kClock, prefix)) return;
        clock_seen_ns_.store(now);
        if (status.run_id() != run_id_.load()) return;
        for (const auto& count : status.overruns_by_participant()) {
          if (count.participant().to_string() == name_) overruns_.store(count.overruns());
        }
      });

  // Every participant reads the control ticks: TICK_STOP ends its run even if it does not step on
  // ticks.
  control_reader_ = p.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      topics::kControl, dds::per_step_qos(32),
      [this](const hil::ClockTick& tick, const dds::SampleInfo& info) {
        on_tick_sample(tick, info);
      });

  status_ = std::make_unique<StatusPublisher>(
      p, name_, timing_.heartbeat,
      [this](hil::ParticipantStatus& status) {
        status.run_id(run_id_.load());
        status.last_step(last_step_.load());
        fill_rejections(status, rejections_);
        status.incompatible_qos(participant_->incompatible_qos_count());
        if (self_free_running_) status.mode(hil::MODE_FREE_RUNNING);
        if (realtime()) {
          status.overruns(self_free_running_ ? rig_overruns_.load() : overruns_.load());
          status.compute(to_idl(compute_.stats()));
          status.state_to_delta(to_idl(state_to_delta_.stats()));
          status.input_age(to_idl(input_age_.stats()));
          status.stale_inputs(input_watchdog_.stale_inputs());
          status.input_max_age_ns(input_watchdog_.max_age_ns());
        }
      },
      [this] {
        check_clock_alive();
        check_latest_input();
        check_clock_conflict();
        log_rejections();
      });
  status_->start();
}

NodeRuntime::~NodeRuntime() {
  stop_free_running_.store(true);
  if (free_running_thread_.joinable()) free_running_thread_.join();
  status_->stop();
  status_->publish();  // the final state
  // The listeners use status_ (a tick arriving now changes the state): no callback may run once it
  // is gone. Seen: a refused hil-monitor record crashed when the run's tick 0 came in meanwhile.
  participant_->close_readers();
  status_.reset();
  participant_.reset();  // deleted, or retired (dds::retire_participants_on_destroy)
}

void NodeRuntime::check_clock_alive() {
  bool in_run;
  {
    std::lock_guard<std::mutex> lock(lifecycle_mutex_);
    in_run = lifecycle_.configured() && !lifecycle_.ended();
  }
  if (ended_.load()) return;
  const std::string lost = protocol::clock_lost(
      clock_seen_ns_.load(), monotonic_ns(),
      std::chrono::duration_cast<std::chrono::nanoseconds>(timing_.peer_lost).count(), in_run);
  if (!lost.empty()) fail(lost);
}

void NodeRuntime::check_clock_conflict() {
  // Two clocks on the domain (two runs on one domain id, a stray hil-clock): a node never runs on
  // with two sources of time. The barrier's other roles are the clock's to police: it refuses two
  // participants in one role and names both.
  if (ended_.load() || run_id_.load() == 0) return;
  const std::string conflict = roles_.conflict(names::kClock, 0, monotonic_ns());
  if (!conflict.empty()) {
    fail(conflict + " on domain " + std::to_string(options_.common.domain_id) +
         " (two runs on one domain id? give each run its own --domain)");
  }
}

void NodeRuntime::log_rejections() {
  if (const std::string summary = rejections_.take_summary(monotonic_ns()); !summary.empty()) {
    log_->warn("{}", summary);
  }
}

bool NodeRuntime::wait_until(const std::function<bool()>& condition,
                             std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (ended_.load() || Shutdown::requested() || std::chrono::steady_clock::now() >= deadline)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

void NodeRuntime::wait_status_delivered(std::chrono::milliseconds timeout) {
  status_->wait_delivered(timeout);
}

Lifecycle::Transition NodeRuntime::apply(LifecycleEvent event, const std::string& message) {
  Lifecycle::Transition t{};
  bool publish = false;
  {
    // The state machine and the status field change together, so two events on two threads
    // cannot publish their states in the opposite order; the write itself is outside the lock.
    std::lock_guard<std::mutex> lock(lifecycle_mutex_);
    t = lifecycle_.apply(event);
    if (t.legal && (t.changed() || !message.empty())) {
      publish = status_->update_state(to_idl_state(t.to), message);
    }
  }
  if (publish) status_->publish();
  if (t.changed()) {
    log_->debug("state {} -> {} ({}){}", to_string(t.from), to_string(t.to), to_string(event),
                message.empty() ? "" : ": " + message);
  } else if (!t.legal) {
    log_->debug("lifecycle: {} ignored in state {}", to_string(event), to_string(t.from));
  }
  return t;
}

LifecyclePhase NodeRuntime::phase() const {
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  return lifecycle_.phase();
}

bool NodeRuntime::started() const {
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  return lifecycle_.started();
}

void NodeRuntime::wait_for_peers() {
  std::string shown;
  auto next_notice = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  const auto deadline = std::chrono::steady_clock::now() + timing_.match_timeout;
  // The roles whose samples this node uses: known and pinned before READY, so every sample of the
  // run (they come after tick 0, which comes after every READY) is judged by its writer.
  auto missing_roles = [this] {
    std::string missing;
    for (const char* role : required_roles_) {
      if (roles_.pin(role, run_id_.load(), monotonic_ns())) continue;
      const std::string conflict = roles_.conflict(role, run_id_.load(), monotonic_ns());
      if (!missing.empty()) missing += ", ";
      missing += conflict.empty() ? "the status of the " + std::string(role) + " of run " +
                                        std::to_string(run_id_.load())
                                  : conflict;
    }
    return missing;
  };
  while (true) {
    std::string missing = peer_check_ ? peer_check_() : std::string();
    if (const std::string roles = missing_roles(); !roles.empty()) {
      missing += (missing.empty() ? "" : ", ") + roles;
    }
    if (missing.empty()) break;
    if (missing != shown) {
      shown = missing;
      // Only the message changes (STARTING stays): the clock's waiting line shows it.
      std::lock_guard<std::mutex> lock(lifecycle_mutex_);
      if (!lifecycle_.ended() &&
          status_->update_state(hil::STATE_STARTING, "waiting for " + missing)) {
        status_->publish();
      }
    }
    if (ended_.load() || Shutdown::requested()) return;  // wait_for_end() says how it ended
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      fail("peers did not match within " +
           std::to_string(
               std::chrono::duration_cast<std::chrono::seconds>(timing_.match_timeout).count()) +
           " s: waiting for " + missing);
      return;
    }
    if (now >= next_notice) {
      log_->info("waiting for {}", missing);
      next_notice = now + std::chrono::seconds(2);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (const char* delay = std::getenv("HIL_FAULT_READY_DELAY_MS"); delay != nullptr) {
    // Fault hook: READY late, after the match (a rig whose start-up is slow). Bounded: 0..60 s.
    const long ms = std::clamp(std::strtol(delay, nullptr, 10), 0L, 60000L);
    log_->warn("fault hook HIL_FAULT_READY_DELAY_MS: READY {} ms late", ms);
    wait_until([] { return false; }, std::chrono::milliseconds(ms));
  }
  for (const char* role : required_roles_) {
    if (const auto holder = roles_.pinned(role)) {
      log_->info("the run's {}: {}", role, holder->describe());
    }
  }
  apply(LifecycleEvent::kPeersMatched);
}

bool NodeRuntime::accept_writer(const char* topic, const dds::SampleInfo& info) noexcept {
  const char* role = topics::writer_role(topic);
  if (role == nullptr) return true;  // status and acks: checked by their readers
  const GuidPrefix prefix = dds::writer_prefix(info);
  if (roles_.is_holder(role, prefix)) return true;
  reject(topic, info, RejectReason::kForeignWriter, [&] {
    const auto holder = roles_.pinned(role);
    return "not a writer of this run's " + std::string(role) +
           (holder ? " (participant " + to_string(holder->prefix) + ")" : std::string()) +
           ": participant " + to_string(prefix) +
           " is foreign to the run, its samples are not used";
  });
  return false;
}

bool NodeRuntime::from_role_holder(const std::string& role,
                                   const dds::SampleInfo& info) const noexcept {
  return roles_.may_be(role, dds::writer_prefix(info));
}

void NodeRuntime::require_role(const char* role) {
  if (std::find(required_roles_.begin(), required_roles_.end(), role) == required_roles_.end()) {
    required_roles_.push_back(role);
  }
}

const Scenario& NodeRuntime::accept_run_config() {
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::milliseconds(static_cast<std::int64_t>(options_.config_timeout_s * 1000));
  hil::RunConfig config;
  bool have = false;
  // The latest configuration of each writer (a few: the clock's, and any foreign one).
  struct Offered {
    hil::RunConfig config;
    dds::SampleInfo info;
  };
  std::map<GuidPrefix, Offered> offered;
  auto next_notice = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!have) {
    if (Shutdown::requested())
      throw std::runtime_error("interrupted while waiting for the run configuration");
    if (ended_.load()) {
      // fail() while waiting (hil-run's recorder when every process of the run has exited: a
      // clock that aborted before this reader matched its configuration writer).
      std::lock_guard<std::mutex> lock(end_mutex_);
      throw std::runtime_error("no run configuration: " + end_reason_);
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      throw std::runtime_error("no run configuration on " + std::string(topics::kRunConfig) +
                               " within " + fmt::format("{:g}", options_.config_timeout_s) +
                               " s (is hil-clock running on domain " +
                               std::to_string(options_.common.domain_id) + "?)");
    }
    if (now >= next_notice) {
      log_->info("waiting for the run configuration from the clock on domain {}",
                 options_.common.domain_id);
      next_notice = now + std::chrono::seconds(2);
    }
    config_reader_.wait_for_data(std::chrono::milliseconds(50));
    dds::SampleInfo info;
    hil::RunConfig sample;
    while (config_reader_.take_next(sample, &info)) {
      const GuidPrefix prefix = dds::writer_prefix(info);
      if (offered.count(prefix) != 0 || offered.size() < 8) offered[prefix] = {sample, info};
    }
    // Only the run's one clock configures it: a second clock on the domain is refused, naming
    // both, and a configuration from any other participant is foreign. The clock's status (every
    // 100 ms) may come after its durable configuration: the configuration waits for it.
    const std::int64_t now_ns = monotonic_ns();
    if (const std::string conflict = roles_.conflict(names::kClock, 0, now_ns); !conflict.empty()) {
      throw std::runtime_error("refusing the run: " + conflict + " on domain " +
                               std::to_string(options_.common.domain_id) +
                               " (two runs on one domain id? give each run its own --domain)");
    }
    const auto clock = roles_.holder(names::kClock, 0, now_ns);
    for (auto it = offered.begin(); clock && it != offered.end();) {
      if (it->first == clock->prefix) {
        config = it->second.config;
        have = true;
        ++it;
      } else {
        reject(topics::kRunConfig, it->second.info, RejectReason::kForeignWriter,
               "a run configuration from participant " + to_string(it->first) +
                   ", which is not the clock (" + clock->describe() + ")");
        it = offered.erase(it);
      }
    }
    if (have && !roles_.pin(names::kClock, 0, now_ns)) have = false;
  }

  Scenario run_scenario;
  try {
    run_scenario = parse_scenario(config.scenario_toml(),
                                  "run configuration " + std::to_string(config.run_id()));
  } catch (const ScenarioError& e) {
    const std::string message =
        std::string("the run configuration's scenario is invalid: ") + e.what();
    apply(LifecycleEvent::kFailed, message);
    throw RunRefused(message);
  }
  if (scenario_digest(run_scenario) != config.scenario_digest().to_string()) {
    const std::string message = "the run configuration's digest does not match its scenario text";
    apply(LifecycleEvent::kFailed, message);
    throw RunRefused(message);
  }
  if (!options_.common.scenario.empty()) {
    const Scenario mine = load_scenario(options_.common.scenario);  // ScenarioError: exit 2 in main
    if (scenario_digest(mine) != config.scenario_digest().to_string()) {
      const std::string message =
          "refusing run " + std::to_string(config.run_id()) + ": its scenario differs from " +
          options_.common.scenario + ": " +
          describe_scenario_difference(to_toml(mine), config.scenario_toml());
      apply(LifecycleEvent::kFailed, message);
      throw RunRefused(message);
    }
  }
  scenario_ = std::move(run_scenario);
  run_config_ = config;
  run_id_.store(config.run_id());
  for (const auto& who : config.acknowledging()) {
    if (who.to_string() == name_) acknowledging_ = true;
  }
  self_free_running_.store(free_running(name_));
  realtime_.store(config.mode() == hil::CLOCK_MODE_REALTIME);
  apply(LifecycleEvent::kConfigured);
  log_->info("run {}: scenario {} ({}), {} steps of {} ns", config.run_id(),
             config.scenario_name().to_string(), config.scenario_digest().to_string(),
             config.steps(), config.dt_ns());
  return scenario_;
}

dds::QosPreset NodeRuntime::data_qos() const {
  return dds::per_step_qos(realtime() ? kRealtimeDataDepth : dds::kDefaultPerStepDepth);
}

void NodeRuntime::subscribe_ticks(std::function<void(const hil::ClockTick&)> on_tick,
                                  bool every_step) {
  on_tick_ = std::move(on_tick);  // set before READY; ticks of this run come only after it
  if (!every_step) return;
  tick_reader_ = participant_->make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      topics::kTick, dds::per_step_qos(32),
      [this](const hil::ClockTick& tick, const dds::SampleInfo& info) {
        on_tick_sample(tick, info);
      });
}

void NodeRuntime::on_tick_sample(const hil::ClockTick& tick, const dds::SampleInfo& info) {
  if (run_id_.load() == 0) return;  // no run yet: no clock pinned, nothing to judge by
  if (!accept_writer(topics::kTick, info)) return;
  if (tick.stamp().run_id() != run_id_.load()) {
    reject(topics::kTick, info, RejectReason::kOtherRun, [&] {
      return "run " + std::to_string(tick.stamp().run_id()) + ", expected " +
             std::to_string(run_id_.load());
    });
    return;
  }
  switch (tick.kind()) {
    case hil::TICK_STEP:
      note_granted(tick.stamp().step());
      if (tick.stamp().step() == 0 && apply(LifecycleEvent::kStarted).changed()) {
        input_watchdog_.watch_from(monotonic_ns());
      }
      if (on_tick_) on_tick_(tick);
      break;
    case hil::TICK_PAUSE:
      apply(LifecycleEvent::kPaused);
      break;
    case hil::TICK_RESUME:
      if (apply(LifecycleEvent::kResumed).changed()) input_watchdog_.watch_from(monotonic_ns());
      break;
    case hil::TICK_STOP:
      if (tick.abort()) {
        end(kExitFailure, "the clock aborted the run");
      } else {
        end(kExitOk, "");
      }
      break;
  }
}

void NodeRuntime::ack(std::uint64_t step, std::int64_t compute_ns, bool ok) {
  last_step_.store(step);
  if (realtime()) compute_.add(compute_ns);
  if (!acknowledging_) return;
  // Acks are cumulative ("done through k"). The clock grants again once every acknowledging
  // participant is at least g - floor(W/2), so only the steps from there on are acked: the one the
  // grant waits for is among them whatever grant this node holds (it holds g' <= g, and k >=
  // g' - floor(W/2) includes k = g - floor(W/2)); a failed step is always reported.
  if (!protocol::ack_due(step, ok, run_config_.grant_window(), realtime(), latest_grant_.load()))
    return;
  hil::StepAck a;
  a.stamp().run_id(run_id_.load());
  a.stamp().step(step);
  a.stamp().t_ns(static_cast<std::int64_t>(step) * run_config_.dt_ns());
  a.participant(name_);
  a.compute_ns(compute_ns);
  a.ok(ok);
  ack_writer_.write(a);
}

bool NodeRuntime::accept_stamp(const hil::StepStamp& stamp, const char* topic,
                               const dds::SampleInfo& info,
                               std::optional<std::uint64_t> expected_step) {
  return judge_stamp(
      protocol::check_barrier_stamp({stamp.run_id(), stamp.step(), stamp.t_ns()}, run_id_.load(),
                                    run_config_.dt_ns(), expected_step),
      topic, info);
}

bool NodeRuntime::judge_stamp(const protocol::StampVerdict& verdict, const char* topic,
                              const dds::SampleInfo& info) {
  if (verdict.ok()) return true;
  reject(topic, info, verdict.reason(), [&] { return verdict.why(); });
  const char* role = topics::writer_role(topic);
  if (verdict.writer_ahead() && realtime() && role != nullptr &&
      roles_.is_holder(role, dds::writer_prefix(info)) && !ended_.load()) {
    fail(protocol::lost_step_message(topic, verdict.expected(), verdict.got(), kRealtimeDataDepth));
  }
  return false;
}

void NodeRuntime::reject(const char* topic, const dds::SampleInfo& info, RejectReason reason,
                         const std::function<std::string()>& why) noexcept {
  if (!rejections_.count(topic, dds::writer_guid_bytes(info), reason)) return;
  try {
    log_->warn(
        "rejected {} sample from writer {}: {} ({}; more of this kind are counted in the "
        "once-a-second summary)",
        topic, dds::writer_guid(info), why(), to_string(reason));
  } catch (...) {
    // Logging failed (out of memory): the rejection is counted all the same.
  }
}

void NodeRuntime::end(int exit_code, const std::string& reason) {
  {
    std::lock_guard<std::mutex> lock(end_mutex_);
    if (ended_.load()) return;
    exit_code_ = exit_code;
    end_reason_ = reason;
    ended_.store(true);
  }
  if (exit_code == kExitOk) {
    apply(LifecycleEvent::kStopped);
  } else {
    apply(LifecycleEvent::kFailed, reason);
    if (!reason.empty()) log_->error("{}", reason);
  }
  end_changed_.notify_all();
}

void NodeRuntime::fail(const std::string& message) {
  end(kExitFailure, message);
}

void NodeRuntime::run_end_hook() {
  if (!end_hook_) return;
  auto hook = std::move(end_hook_);
  end_hook_ = nullptr;
  try {
    hook();
  } catch (const std::exception& e) {
    log_->error("end of run: {}", e.what());
  }
}

int NodeRuntime::wait_for_end() {
  std::unique_lock<std::mutex> lock(end_mutex_);
  while (!ended_.load()) {
    end_changed_.wait_for(lock, std::chrono::milliseconds(50));
    if (!ended_.load() && Shutdown::requested()) {
      lock.unlock();
      end(kExitInterrupted, "interrupted by signal " + std::to_string(Shutdown::signal_number()));
      lock.lock();
    }
  }
  return exit_code_;
}

int run_node_main(int argc, char** argv, const std::string& name, const std::string& description,
                  const NodeFactory& make_node, const std::function<void(CLI::App&)>& add_options) {
  CLI::App app{description};
  NodeOptions options;
  add_node_options(app, options);
  if (add_options) add_options(app);
  if (const int status = parse_command_line(app, argc, argv); status >= 0) return status;
  auto log = make_logger(name, options.common.log_level, options.common.log_file);
  Shutdown::install();
  dds::retire_participants_on_destroy();  // UDP only: end without announcing the removal
  int status = kExitFailure;
  std::unique_ptr<NodeRuntime> runtime;
  std::shared_ptr<void> node;
  try {
    runtime = std::make_unique<NodeRuntime>(name, options, log);
    const Scenario& scenario = runtime->accept_run_config();
    node = make_node(*runtime, scenario);
    runtime->wait_for_peers();  // READY, unless the run ended meanwhile
    if (runtime->phase() == LifecyclePhase::kReady) log->info("ready");
    status = runtime->wait_for_end();
    runtime->run_end_hook();  // the safe state
  } catch (const ScenarioError& e) {
    log->error("{}", e.what());
    if (runtime) runtime->apply(LifecycleEvent::kFailed, e.what());
    status = kExitUsage;
  } catch (const dds::SecurityError& e) {  // a bad keystore file, named: like a bad scenario
    log->error("{}", e.what());
    status = kExitUsage;
  } catch (const RunRefused& e) {
    log->error("{}", e.what());
    // The refusal (status ERROR with the reason) must reach the clock before this participant goes.
    if (runtime) runtime->wait_status_delivered(std::chrono::milliseconds(500));
    status = kExitUsage;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    if (runtime) runtime->apply(LifecycleEvent::kFailed, e.what());
    status = Shutdown::requested() ? kExitInterrupted : kExitFailure;
  }
  if (runtime && node) runtime->run_end_hook();  // a failure after the node existed: safe state too
  exit_if_teardown_hangs(status);
  runtime.reset();  // deletes (or retires) the participant: no callback runs after this
  node.reset();
  log->info("exit {}", status);
  if (dds::participants_retired()) exit_skipping_teardown(status);
  return status;
}

}  // namespace hil::common
