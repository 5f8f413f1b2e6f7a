// hil-clock: the clock master of a distributed run (docs/lockstep.md). Publishes the run
// configuration (durable), waits (bounded) for every required participant to be READY, then grants
// steps (lockstep) or ticks them on the wall clock (real time) and ends the run with TICK_STOP. A
// participant whose heartbeat stops, that reports ERROR, or that does not finish a step in time
// ends the run with an error naming it. SIGUSR1 pauses, SIGUSR2 resumes. The logic is ClockCore
// (clock/include/hil/clock/clock_core.hpp); this file is its DDS side, its time and its signals.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <random>
#include <thread>

#include "hil/clock/clock_core.hpp"
#include "hil/common/enum_names.hpp"
#include "hil/framework/node.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;
using hil::clock::ClockCore;
using hil::clock::TickKind;

std::atomic<int> g_pause_request{0};  // +1 pause, -1 resume (set by signal handlers)
extern "C" void on_pause_signal(int signal_number) {
  g_pause_request.store(signal_number == SIGUSR1 ? 1 : -1);
}

// The lockstep grant window's default and bound. The bound keeps every step a barrier participant
// has not taken yet in its writers' history: a data writer keeps kDefaultPerStepDepth (8) samples,
// and the plant publishes state k+1 with its ack of k, so at most W + 1 samples of a topic are in
// flight past the slowest acknowledging participant (the recorder).
constexpr std::int64_t kDefaultWindow = 4;
constexpr std::int64_t kMaxWindow = 6;

struct ClockOptions {
  NodeOptions node;
  RealtimeOptions realtime;
  double rtf = 0.0;
  double wait_timeout_s = 15.0;
  double step_timeout_s = 2.0;
  // Lockstep grant window W (docs/lockstep.md): steps granted beyond the last completed one.
  std::int64_t window = kDefaultWindow;
  std::vector<std::string> required = {names::kPlant, names::kActuator, names::kController};
};

hil::TickKind to_idl(TickKind kind) {
  static constexpr hil::common::EnumName<TickKind, hil::TickKind> kKinds[] = {
      {TickKind::kStep, hil::TICK_STEP},
      {TickKind::kPause, hil::TICK_PAUSE},
      {TickKind::kResume, hil::TICK_RESUME},
      {TickKind::kStop, hil::TICK_STOP}};
  return hil::common::name_of(kind, kKinds, hil::TICK_STOP);
}

// CLOCK_MONOTONIC and this process's signals.
class ProcessEnvironment : public hil::clock::ClockEnvironment {
 public:
  explicit ProcessEnvironment(int spin_us) : spin_ns_(static_cast<std::int64_t>(spin_us) * 1000) {}
  std::int64_t now_ns() override { return monotonic_ns(); }
  // Sleeps until the deadline; with --spin-us, sleeps until spin_us before it and spins the rest
  // (a timer wake-up is late by the machine's scheduling latency, tens of us on a VM).
  void sleep_until_ns(std::int64_t deadline_ns) override {
    const std::int64_t wake_ns = deadline_ns - spin_ns_;
    timespec ts{static_cast<time_t>(wake_ns / 1'000'000'000),
                static_cast<long>(wake_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    while (spin_ns_ > 0 && monotonic_ns() < deadline_ns) {
    }
  }
  void sleep_for_ns(std::int64_t duration) override {
    std::this_thread::sleep_for(std::chrono::nanoseconds(duration));
  }
  int take_pause_request() override { return g_pause_request.exchange(0); }
  int interrupt_signal() override {
    if (!Shutdown::requested()) return 0;
    return Shutdown::signal_number() > 0 ? Shutdown::signal_number() : SIGTERM;
  }

 private:
  const std::int64_t spin_ns_;
};

// The real-time ticker's scheduling: 1 ns timer slack, and SCHED_FIFO with --rt-priority.
void set_up_ticker_thread(const RealtimeOptions& realtime, spdlog::logger& log) {
  // The kernel may defer a timer by the thread's slack (50 us by default): ask for 1 ns.
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (realtime.rt_priority <= 0) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    log.warn("--rt-priority: mlockall refused ({}); page faults may add jitter",
             std::strerror(errno));
  }
  sched_param param{};
  param.sched_priority = realtime.rt_priority;
  if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); error != 0) {
    log.warn("--rt-priority {}: SCHED_FIFO refused ({}); the ticker runs at normal priority",
             realtime.rt_priority, std::strerror(error));
  } else {
    log.info("ticker thread: SCHED_FIFO priority {}", realtime.rt_priority);
  }
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::uint64_t fresh_run_id() {
  std::random_device entropy;
  const std::uint64_t id = (static_cast<std::uint64_t>(entropy()) << 32 | entropy()) ^
                           static_cast<std::uint64_t>(monotonic_ns());
  return id == 0 ? 1 : id;
}

hil::clock::ClockSettings settings_from(const ClockOptions& options, const Scenario& scenario) {
  hil::clock::ClockSettings s;
  s.run_id = fresh_run_id();
  s.steps = scenario.steps();
  s.dt_ns = scenario.dt_ns();
  s.domain_id = options.node.common.domain_id;
  s.required = options.required;
  s.free_running = options.realtime.free_running;
  s.realtime = options.realtime.realtime();
  s.rtf = options.rtf;
  s.window = options.window;
  s.wait_timeout_s = options.wait_timeout_s;
  s.step_timeout_s = options.step_timeout_s;
  std::vector<std::string> everyone = options.required;
  everyone.insert(everyone.end(), s.free_running.begin(), s.free_running.end());
  everyone.push_back(names::kClock);
  for (const auto& name : everyone) {
    if (const long after = options.realtime.hard_after(name); after > 0) s.hard_after[name] = after;
    if (options.realtime.stale_hard(name)) s.stale_hard.insert(name);
  }
  return s;
}

// The clock on the DDS domain: its participant, the run configuration, ticks out, statuses and
// acks in (each handed to the core as it arrives), and its own heartbeat.
class ClockNode : public hil::clock::ClockTransport {
 public:
  ClockNode(const ClockOptions& options, const Scenario& scenario,
            std::shared_ptr<spdlog::logger> log)
      : options_(options),
        scenario_(scenario),
        log_(std::move(log)),
        environment_(options.realtime.spin_us),
        dt_ns_(scenario.dt_ns()) {
    const auto transport = hdds::transport_from(options.node.common, options.node.transport_extras);
    log_->info("clock: domain {}, {}", options.node.common.domain_id, hdds::describe(transport));
    participant_ = std::make_unique<hdds::Participant>(transport, options.node.common.domain_id,
                                                       names::kClock);
    auto& p = *participant_;
    config_writer_ = p.make_writer<hil::RunConfig, hil::RunConfigPubSubType>(topics::kRunConfig,
                                                                             hdds::durable_qos());
    tick_writer_ = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(topics::kTick,
                                                                           hdds::per_step_qos(32));
    control_writer_ = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(
        topics::kControl, hdds::per_step_qos(32));
    hil::clock::ClockSettings settings = settings_from(options, scenario);
    run_id_ = settings.run_id;
    core_ = std::make_unique<ClockCore>(std::move(settings), *this, environment_, log_,
                                        [this] { set_up_ticker_thread(options_.realtime, *log_); });
    status_reader_ = p.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
        topics::kStatus, hdds::status_qos(64),
        [this](const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
          on_status(s, info);
        });
    ack_reader_ = p.make_reader<hil::StepAck, hil::StepAckPubSubType>(
        topics::kAck, hdds::per_step_qos(64),
        [this](const hil::StepAck& a, const hdds::SampleInfo& info) { on_ack(a, info); });
    status_ = std::make_unique<StatusPublisher>(
        p, names::kClock, std::chrono::milliseconds(100),
        [this](hil::ParticipantStatus& status) {
          status.run_id(run_id_);
          status.last_step(core_->last_step());
          fill_rejections(status, core_->rejections());
          status.incompatible_qos(participant_->incompatible_qos_count());
          if (options_.realtime.realtime()) fill_timing(status);
        },
        [this] { log_rejections(); });
    status_->start();
  }

  ~ClockNode() override {
    status_.reset();
    participant_->close_readers();  // no callback into the core once it is gone
    core_.reset();
    participant_.reset();
  }

  int run() {
    publish_config();
    if (options_.realtime.realtime()) {
      log_->info(
          "real-time mode: tick k at t0 + k x {} ns; overrun policy: {}; free-running: {}", dt_ns_,
          describe_policies(),
          options_.realtime.free_running.empty() ? "none" : join(options_.realtime.free_running));
    }
    return core_->run();
  }

  // ClockTransport.
  void publish_tick(TickKind kind, std::uint64_t step, bool abort) override {
    hil::ClockTick tick;
    tick.stamp().run_id(run_id_);
    tick.stamp().step(step);
    tick.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
    tick.kind(to_idl(kind));
    tick.dt_ns(dt_ns_);
    tick.wall_time_ns(monotonic_ns());
    tick.abort(abort);
    if (kind == TickKind::kStep) tick_writer_.write(tick);
    if (kind != TickKind::kStep || step == 0) control_writer_.write(tick);
  }
  void set_state(LifecyclePhase state, const std::string& message) override {
    status_->set_state(to_idl_state(state), message);
  }
  bool endpoints_matched() const override {
    return control_writer_.matched_count() >=
               options_.required.size() + options_.realtime.free_running.size() &&
           ack_reader_.matched_count() >= core_->acknowledging().size();
  }
  std::string matching_summary() const override {
    return "endpoint matching: " + std::to_string(control_writer_.matched_count()) + " of " +
           std::to_string(options_.required.size() + options_.realtime.free_running.size()) +
           " readers of " + topics::kControl + ", " + std::to_string(ack_reader_.matched_count()) +
           " of " + std::to_string(core_->acknowledging().size()) + " writers of " + topics::kAck;
  }

 private:
  void publish_config() {
    hil::RunConfig config;
    config.run_id(run_id_);
    config.scenario_name(scenario_.name.substr(0, 63));
    config.scenario_digest(scenario_digest(scenario_));
    config.scenario_toml(to_toml(scenario_));
    config.dt_ns(dt_ns_);
    config.steps(scenario_.steps());
    config.mode(options_.realtime.realtime() ? hil::CLOCK_MODE_REALTIME : hil::CLOCK_MODE_LOCKSTEP);
    for (const auto& name : options_.realtime.free_running) config.free_running().push_back(name);
    config.real_time_factor(options_.rtf);
    for (const auto& name : options_.required) config.required().push_back(name);
    for (const auto& name : core_->acknowledging()) config.acknowledging().push_back(name);
    config.grant_window(static_cast<std::uint32_t>(core_->window()));
    config_writer_.write(config);
    log_->info("run {}: scenario {} ({}), required: {}", run_id_, scenario_.name,
               config.scenario_digest().to_string(), join(options_.required));
  }

  // Listener callbacks: copy the sample into the core's terms (nothing here can throw on a
  // foreign sample: strings are bounded, enums mapped).
  void on_status(const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
    hil::clock::PeerStatus peer;
    peer.name = s.participant().to_string();
    peer.run_id = s.run_id();
    peer.state = to_phase(s.state());
    peer.message = s.message().to_string();
    peer.host = s.host().to_string();
    peer.pid = s.pid();
    peer.stale_inputs = s.stale_inputs();
    peer.input_max_age_ns = s.input_max_age_ns();
    peer.prefix = hdds::writer_prefix(info);
    core_->on_status(peer);
  }
  void on_ack(const hil::StepAck& a, const hdds::SampleInfo& info) {
    // Stamped before any lock: the ticker holds the core's while it publishes, and a publish can
    // block (a write to a stalled peer's shared-memory port).
    const std::int64_t arrived_ns = monotonic_ns();
    hil::clock::StepAckSample ack;
    ack.participant = a.participant().to_string();
    ack.run_id = a.stamp().run_id();
    ack.step = a.stamp().step();
    ack.ok = a.ok();
    ack.writer = [&info] { return hdds::writer_guid(info); };
    ack.prefix = hdds::writer_prefix(info);
    ack.guid = hdds::writer_guid_bytes(info);
    core_->on_ack(ack, arrived_ns);
  }

  // The acks rejected since the last summary, at most once a second (heartbeat thread).
  void log_rejections() {
    if (const std::string summary = core_->take_rejection_summary(monotonic_ns());
        !summary.empty()) {
      log_->warn("{}", summary);
    }
  }

  void fill_timing(hil::ParticipantStatus& status) {
    const hil::clock::ClockTiming timing = core_->timing();
    status.overruns(timing.total_overruns);
    status.tick_jitter(to_idl(timing.tick_jitter));
    status.overruns_by_participant().clear();
    for (std::size_t i = 0; i < timing.overruns.size() && i < 8; ++i) {
      hil::OverrunCount count;
      count.participant(timing.overruns[i].first);
      count.overruns(timing.overruns[i].second);
      status.overruns_by_participant().push_back(count);
    }
  }

  std::string describe_policies() const {
    std::string out;
    for (const auto& name : options_.required) {
      out += (out.empty() ? "" : ", ") + name + "=" +
             (options_.realtime.hard_after(name) > 1
                  ? "hard:" + std::to_string(options_.realtime.hard_after(name))
                  : std::string(options_.realtime.hard(name) ? "hard" : "soft"));
    }
    return out;
  }

  const ClockOptions options_;
  const Scenario& scenario_;
  std::shared_ptr<spdlog::logger> log_;
  ProcessEnvironment environment_;
  const std::int64_t dt_ns_;
  std::uint64_t run_id_ = 0;
  std::unique_ptr<hdds::Participant> participant_;
  hdds::Writer<hil::RunConfig, hil::RunConfigPubSubType> config_writer_;
  hdds::Writer<hil::ClockTick, hil::ClockTickPubSubType> tick_writer_;
  hdds::Writer<hil::ClockTick, hil::ClockTickPubSubType> control_writer_;
  std::unique_ptr<ClockCore> core_;
  hdds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
  hdds::Reader<hil::StepAck, hil::StepAckPubSubType> ack_reader_;
  std::unique_ptr<StatusPublisher> status_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-clock: the clock master of a distributed run (lockstep or real time)"};
  ClockOptions options;
  add_node_options(app, options.node);
  add_realtime_options(app, options.realtime);
  app.add_option("--rtf", options.rtf, "real-time factor: 0 = as fast as possible, 1 = real time")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--wait-timeout-s", options.wait_timeout_s,
                 "how long to wait for the participants")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--step-timeout-s", options.step_timeout_s,
                 "longest a step may take before the run aborts")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  app.add_option("--window", options.window,
                 "lockstep, as fast as possible: steps granted ahead of the last completed one "
                 "(1 = one tick per step, the clock on every step's path; docs/lockstep.md)")
      ->check(CLI::Range(std::int64_t{1}, kMaxWindow))
      ->capture_default_str();
  // Beyond the four known names, any participant name (at most 31 characters, as StepAck and
  // ParticipantStatus carry it): an extra participant that records, e.g. hil-monitor record
  // --barrier.
  app.add_option("--required", options.required,
                 "participants in the barrier (plant, actuator, controller, recorder, or the "
                 "name of an extra participant)")
      ->delimiter(',')
      ->check(CLI::Validator([](std::string& name) -> std::string { return names::check(name); },
                             "NAME"))
      ->capture_default_str();
  if (const int status = parse_command_line(app, argc, argv); status >= 0) return status;
  auto log =
      make_logger(names::kClock, options.node.common.log_level, options.node.common.log_file);
  if (options.node.common.scenario.empty()) {
    log->error("--scenario is required");
    return kExitUsage;
  }
  std::sort(options.required.begin(), options.required.end());
  options.required.erase(std::unique(options.required.begin(), options.required.end()),
                         options.required.end());
  if (const std::string error = check_realtime_options(options.realtime, options.rtf > 0);
      !error.empty()) {
    log->error("{}", error);
    return kExitUsage;
  }
  for (const auto& rig : options.realtime.free_running) {
    options.required.erase(std::remove(options.required.begin(), options.required.end(), rig),
                           options.required.end());
  }
  if (options.required.size() > 16) {  // RunConfig.required is a sequence of at most 16 names
    log->error("{} participants in the barrier: at most 16", options.required.size());
    return kExitUsage;
  }
  if (options.required.empty()) {
    log->error("no participant left in the barrier (--required minus --free-running)");
    return kExitUsage;
  }
  Shutdown::install();
  std::signal(SIGUSR1, on_pause_signal);
  std::signal(SIGUSR2, on_pause_signal);
  try {
    const Scenario scenario = load_scenario(options.node.common.scenario);
    hdds::retire_participants_on_destroy();  // UDP only: end without announcing the removal
    int status = kExitFailure;
    {
      ClockNode clock(options, scenario, log);
      status = clock.run();
      exit_if_teardown_hangs(status);
    }  // ~ClockNode deletes (or retires) the participant
    log->info("exit {}", status);
    if (hdds::participants_retired()) exit_skipping_teardown(status);
    return status;
  } catch (const ScenarioError& e) {
    log->error("{}", e.what());
    return kExitUsage;
  } catch (const hdds::SecurityError& e) {  // a bad keystore file, named
    log->error("{}", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailure;
  }
}
