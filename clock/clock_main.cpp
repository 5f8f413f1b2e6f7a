// hil-clock: the clock master of a distributed run (docs/lockstep.md). Publishes the run
// configuration (durable), waits (bounded) for every required participant to be READY, then
// publishes tick k only after every required participant acknowledged step k-1; ends the run with
// TICK_STOP. A participant whose heartbeat stops, that reports ERROR, or that does not finish a
// step in time ends the run with an error naming it. SIGUSR1 pauses, SIGUSR2 resumes.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "hil/common/node.hpp"

#include <spdlog/fmt/fmt.h>

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;
using Clock = std::chrono::steady_clock;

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

struct PeerView {
  std::int64_t seen_ns = 0;  // monotonic ns of the last heartbeat
  hil::LifecycleState state = hil::STATE_STARTING;
  std::uint64_t run_id = 0;
  std::string message;
  std::string host;
  std::int32_t pid = 0;
  std::uint64_t stale_inputs = 0;  // steps computed from a stale rig sample (its watchdog)
  std::int64_t input_max_age_ns = 0;
};

// A participant that waits only for its peers' endpoints (its status message says "waiting for
// ..."): not a cause of the wait, only waiting with the clock.
bool only_waiting_for_peers(const PeerView& peer) {
  return peer.seen_ns != 0 && peer.state == hil::STATE_STARTING &&
         peer.message.rfind("waiting for ", 0) == 0;
}

class ClockMaster {
 public:
  ClockMaster(const ClockOptions& options, const Scenario& scenario,
              std::shared_ptr<spdlog::logger> log)
      : options_(options),
        scenario_(scenario),
        log_(std::move(log)),
        steps_(scenario.steps()),
        dt_ns_(scenario.dt_ns()) {
    const auto transport = hdds::transport_from(options.node.common, options.node.transport_extras);
    log_->info("clock: domain {}, {}", options.node.common.domain_id, hdds::describe(transport));
    participant_ = std::make_unique<hdds::Participant>(transport, options.node.common.domain_id,
                                                       names::kClock);
    auto& p = *participant_;
    std::random_device entropy;
    run_id_ = (static_cast<std::uint64_t>(entropy()) << 32 | entropy()) ^
              static_cast<std::uint64_t>(monotonic_ns());
    if (run_id_ == 0) run_id_ = 1;
    realtime_ = options.realtime.realtime();
    for (std::size_t i = 0; i < options.required.size(); ++i) index_[options.required[i]] = i;
    // Free-running rigs are outside the barrier (no acks, no overruns) but not outside the run: the
    // clock waits for their READY before tick 0 (their start handshake, docs/rig-integration.md)
    // and watches their heartbeat like everyone else's, so a rig that dies fails the run.
    rigs_ = options.realtime.free_running;
    for (std::size_t i = 0; i < rigs_.size(); ++i) rig_index_[rigs_[i]] = i;
    rig_peers_.resize(rigs_.size());
    // Acks come from the ends of the step's causal chain (docs/lockstep.md): the plant (its ack of
    // k follows u_k and delta_k) and the recorders (hil-run's, and any extra participant such as
    // hil-monitor record --barrier: nothing else follows from their completion); without a plant
    // in the barrier, from everyone.
    for (const auto& name : options.required) {
      if (name != names::kActuator && name != names::kController) acknowledging_.push_back(name);
    }
    if (realtime_ || std::find(acknowledging_.begin(), acknowledging_.end(), names::kPlant) ==
                         acknowledging_.end()) {
      // Real time: everyone in the barrier acknowledges, so the clock can tell who overran.
      acknowledging_ = options.required;
    }
    for (const auto& name : acknowledging_) acknowledging_index_.push_back(index_.at(name));
    peers_.resize(options.required.size());
    last_acked_.assign(options.required.size(), -1);
    window_ = (realtime_ || options.rtf > 0) ? 1 : options.window;
    ack_arrivals_.assign(options.required.size(), std::vector<AckArrival>(kAckHistory));
    // One more slot than participants: the clock's own, for a tick it published late.
    overruns_.assign(options.required.size() + 1, 0);
    overrun_streak_.assign(options.required.size() + 1, 0);
    streak_start_.assign(options.required.size() + 1, 0);
    chain_ = causal_chain();

    config_writer_ = p.make_writer<hil::RunConfig, hil::RunConfigPubSubType>(topics::kRunConfig,
                                                                             hdds::durable_qos());
    tick_writer_ = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(topics::kTick,
                                                                           hdds::per_step_qos(32));
    control_writer_ = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(
        topics::kControl, hdds::per_step_qos(32));
    status_reader_ = p.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
        topics::kStatus, hdds::status_qos(64),
        [this](const hil::ParticipantStatus& s, const hdds::SampleInfo&) { on_status(s); });
    ack_reader_ = p.make_reader<hil::StepAck, hil::StepAckPubSubType>(
        topics::kAck, hdds::per_step_qos(64),
        [this](const hil::StepAck& a, const hdds::SampleInfo& info) { on_ack(a, info); });

    status_ = std::make_unique<StatusPublisher>(p, names::kClock, std::chrono::milliseconds(100),
                                                [this](hil::ParticipantStatus& status) {
                                                  status.run_id(run_id_);
                                                  status.last_step(last_step_.load());
                                                  if (realtime_) fill_timing(status);
                                                });
    status_->start();
  }

  ~ClockMaster() {
    status_.reset();
    participant_.reset();
  }

  int run() {
    publish_config();
    if (!wait_until_ready()) return finish_with_error();
    log_->info("all {} participants ready; {} steps of {} ns{}", options_.required.size(), steps_,
               dt_ns_,
               options_.rtf > 0 ? " at real-time factor " + std::to_string(options_.rtf)
                                : ", as fast as possible");
    if (!realtime_) log_->info("lockstep grant window: {} step(s)", window_);
    set_state(hil::STATE_RUNNING, "");
    start_ns_ = monotonic_ns();
    if (realtime_) {
      log_->info(
          "real-time mode: tick k at t0 + k x {} ns; overrun policy: {}; free-running: {}", dt_ns_,
          describe_policies(),
          options_.realtime.free_running.empty() ? "none" : join(options_.realtime.free_running));
      ticker_ = std::thread([this] { run_ticker(); });
      {
        std::lock_guard<std::mutex> lock(step_mutex_);
        step_started_ns_ = monotonic_ns();
      }
      const int status = supervise();
      stop_ticker_.store(true);
      if (ticker_.joinable()) ticker_.join();
      return status;
    }
    {
      std::lock_guard<std::mutex> lock(step_mutex_);
      step_started_ns_ = monotonic_ns();
      publish_tick_locked(hil::TICK_STEP, 0);  // the start: every participant reads it
      grant_locked();                          // and, with W > 1, the window's first steps
    }
    return supervise();
  }

 private:
  void publish_config() {
    hil::RunConfig config;
    config.run_id(run_id_);
    config.scenario_name(scenario_.name.substr(0, 63));
    config.scenario_digest(scenario_digest(scenario_));
    config.scenario_toml(to_toml(scenario_));
    config.dt_ns(dt_ns_);
    config.steps(steps_);
    config.mode(realtime_ ? hil::CLOCK_MODE_REALTIME : hil::CLOCK_MODE_LOCKSTEP);
    for (const auto& name : options_.realtime.free_running) config.free_running().push_back(name);
    config.real_time_factor(options_.rtf);
    for (const auto& name : options_.required) config.required().push_back(name);
    for (const auto& name : acknowledging_) config.acknowledging().push_back(name);
    config_writer_.write(config);
    log_->info("run {}: scenario {} ({}), required: {}", run_id_, scenario_.name,
               config.scenario_digest().to_string(), join(options_.required));
  }

  static std::string join(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  }

  void on_status(const hil::ParticipantStatus& s) {
    const std::string name = s.participant().to_string();
    PeerView* found = nullptr;
    std::lock_guard<std::mutex> lock(peers_mutex_);
    if (const auto it = index_.find(name); it != index_.end()) {
      found = &peers_[it->second];
    } else if (const auto rig = rig_index_.find(name); rig != rig_index_.end()) {
      found = &rig_peers_[rig->second];
    } else {
      return;
    }
    PeerView& peer = *found;
    // A status of another run (a stale process on this domain) is ignored, except errors before a
    // participant accepted any run (a refused configuration has run id 0).
    if (s.run_id() != run_id_ && !(s.run_id() == 0 && s.state() == hil::STATE_ERROR)) {
      if (s.run_id() != 0) return;
    }
    // Two processes in one role of this run (a forgotten simulated plant next to the rig, a
    // plant started twice): refused, naming both. Both took this run's configuration, so both
    // would feed its consumers.
    const std::string host = s.host().to_string();
    const bool other_process = peer.pid != 0 && (peer.pid != s.pid() || peer.host != host);
    if (other_process && peer.run_id == run_id_) {
      // Of this run, or about to take it: a process that has accepted no configuration yet (run
      // id 0, STARTING) takes this one, the durable RunConfig, as soon as it reads it.
      if ((s.run_id() == run_id_ || (s.run_id() == 0 && s.state() == hil::STATE_STARTING)) &&
          duplicate_.empty()) {
        duplicate_ = "two participants named " + name + " in this run: pid " +
                     std::to_string(peer.pid) + " on " + peer.host + " and pid " +
                     std::to_string(s.pid()) + " on " + host + " (stop one of them)";
      }
      return;  // the first one of this run stays the one watched
    }
    peer.stale_inputs = s.stale_inputs();
    peer.input_max_age_ns = s.input_max_age_ns();
    peer.seen_ns = monotonic_ns();
    peer.state = s.state();
    peer.run_id = s.run_id();
    peer.message = s.message().to_string();
    peer.host = s.host().to_string();
    peer.pid = s.pid();
  }

  void on_ack(const hil::StepAck& a, const hdds::SampleInfo& info) {
    // Stamped before the lock: the ticker holds it while it publishes, and a publish can block
    // (a write to a stalled peer's shared-memory port), so the arrival time is taken here.
    const std::int64_t arrived_ns = monotonic_ns();
    if (a.stamp().run_id() != run_id_) {
      log_->warn("rejected {} sample from writer {}: run {}, expected {}", topics::kAck,
                 hdds::writer_guid(info), a.stamp().run_id(), run_id_);
      return;
    }
    const auto it = index_.find(a.participant().to_string());
    if (it == index_.end()) return;
    std::lock_guard<std::mutex> lock(step_mutex_);
    if (realtime_) {
      on_realtime_ack_locked(it->second, a, info, arrived_ns);
      return;
    }
    on_lockstep_ack_locked(it->second, a, info);
  }

  // Lockstep: each acknowledging participant acknowledges the steps granted to it in order; a step
  // is complete when all have. Completing steps moves the window (grant_locked).
  void on_lockstep_ack_locked(std::size_t who, const hil::StepAck& a,
                              const hdds::SampleInfo& info) {
    if (finished_) return;
    const auto step = static_cast<std::int64_t>(a.stamp().step());
    if (step <= last_acked_[who] || step > static_cast<std::int64_t>(current_step_)) {
      log_->warn("rejected {} sample from {} (writer {}): step {}, expected {}..{}", topics::kAck,
                 a.participant().to_string(), hdds::writer_guid(info), step, last_acked_[who] + 1,
                 current_step_);
      return;
    }
    if (!a.ok()) {
      abort_reason_ =
          a.participant().to_string() + " could not compute step " + std::to_string(step);
      return;
    }
    last_acked_[who] = step;
    const std::int64_t done = completed_step_locked();
    if (done <= completed_) return;
    completed_ = done;
    step_started_ns_ = monotonic_ns();  // the step timeout counts from the last progress
    if (completed_ + 1 >= static_cast<std::int64_t>(steps_)) {
      finished_ = true;
      return;
    }
    if (paused_ || options_.rtf > 0) {
      // The supervisor publishes the next tick (pacing: one step per deadline; or the resume).
      step_complete_ = completed_ == static_cast<std::int64_t>(current_step_);
      return;
    }
    grant_locked();  // as fast as possible: from this thread
  }

  // Lockstep, as fast as possible: grant through completed + W once at most W/2 granted steps are
  // still outstanding (W = 1: the next step as soon as the last one completed, one tick per step;
  // W = 4: a tick every other step). A tick TICK_STEP k grants every step up to k: the nodes
  // compute step k once they hold tick j >= k and their inputs stamped k (docs/lockstep.md).
  void grant_locked() {
    if (realtime_ || options_.rtf > 0 || paused_) return;
    const std::int64_t granted = static_cast<std::int64_t>(current_step_);
    if (granted - completed_ > window_ / 2) return;
    const std::int64_t next =
        std::min<std::int64_t>(completed_ + window_, static_cast<std::int64_t>(steps_) - 1);
    if (next > granted) publish_tick_locked(hil::TICK_STEP, static_cast<std::uint64_t>(next));
  }

  // Real time: acks of several steps may be outstanding (the chain slips behind the ticks after an
  // overrun and catches up); each participant's acks come in step order.
  void on_realtime_ack_locked(std::size_t who, const hil::StepAck& a, const hdds::SampleInfo& info,
                              std::int64_t arrived_ns) {
    const auto step = static_cast<std::int64_t>(a.stamp().step());
    if (finished_) return;
    if (step <= last_acked_[who] || step >= static_cast<std::int64_t>(steps_)) {
      log_->warn("rejected {} sample from {} (writer {}): step {} after step {}", topics::kAck,
                 a.participant().to_string(), hdds::writer_guid(info), step, last_acked_[who]);
      return;
    }
    if (!a.ok()) {
      abort_reason_ =
          a.participant().to_string() + " could not compute step " + std::to_string(step);
      return;
    }
    last_acked_[who] = step;
    ack_arrivals_[who][static_cast<std::size_t>(step) % kAckHistory] = {step, arrived_ns};
    const std::int64_t done = completed_step_locked();
    if (done > completed_) {
      completed_ = done;
      step_started_ns_ = monotonic_ns();  // the watchdog: progress was made
    }
    if (completed_ + 1 >= static_cast<std::int64_t>(steps_)) finished_ = true;
  }

  // The last step every acknowledging participant finished (-1: none).
  std::int64_t completed_step_locked() const {
    std::int64_t done = std::numeric_limits<std::int64_t>::max();
    for (const std::size_t i : acknowledging_index_) done = std::min(done, last_acked_[i]);
    return done;
  }

  // The order in which the participants in the barrier do their part of a step, from the tick
  // (docs/realtime.md): controller, actuator, plant; with a free-running actuator the plant
  // publishes state k on tick k before the controller computes u_k. The recorder comes last.
  std::vector<std::size_t> causal_chain() const {
    const bool rig_actuator = options_.realtime.is_free_running(names::kActuator);
    const std::vector<std::string> order =
        rig_actuator ? std::vector<std::string>{names::kPlant, names::kController, names::kRecorder}
                     : std::vector<std::string>{names::kController, names::kActuator, names::kPlant,
                                                names::kRecorder};
    std::vector<std::size_t> chain;
    for (const auto& name : order) {
      if (index_.count(name) != 0u) chain.push_back(index_.at(name));
    }
    // Extra participants (hil-run --expect) come after the recorder: like it, they consume the
    // step's samples and hold nothing anyone else waits for.
    for (std::size_t i = 0; i < options_.required.size(); ++i) {
      if (std::find(order.begin(), order.end(), options_.required[i]) == order.end()) {
        chain.push_back(i);
      }
    }
    return chain;
  }

  // A run of consecutive overruns of participant `i` ends at tick `step`: a long one (a stall, not
  // a scheduling hiccup) is logged with the ticks it covered.
  void end_streak_locked(std::size_t i, std::uint64_t step) {
    if (overrun_streak_[i] >= 10) {
      log_->warn("overrun streak: {} held the chain for {} consecutive ticks ({}..{})",
                 slot_name(i), overrun_streak_[i], streak_start_[i], step - 1);
    }
    overrun_streak_[i] = 0;
  }

  // The name an overrun slot is charged to: a participant, or the clock (the last slot).
  const std::string& slot_name(std::size_t slot) const {
    static const std::string clock_name = names::kClock;
    return slot < options_.required.size() ? options_.required[slot] : clock_name;
  }

  // The slots reported: every participant's, and the clock's only if it overran. With
  // timing_mutex_ held.
  std::size_t reported_slots_locked() const {
    return options_.required.size() + (overruns_.back() > 0 ? 1 : 0);
  }

  // Who holds the earliest unfinished part of the steps now (ties: the earliest in the chain).
  std::size_t blocking_participant_locked() const {
    std::size_t best = chain_.front();
    for (const std::size_t who : chain_) {
      if (last_acked_[who] < last_acked_[best]) best = who;
    }
    return best;
  }

  // The last step participant `who` had finished by `deadline_ns` (-1: none), from the arrival
  // times of its acknowledgements. Steps older than the history count as finished in time.
  std::int64_t finished_by_locked(std::size_t who, std::int64_t deadline_ns) const {
    const std::int64_t last = last_acked_[who];
    const std::int64_t oldest = std::max<std::int64_t>(-1, last - kHistorySteps);
    for (std::int64_t s = last; s > oldest; --s) {
      const AckArrival& a = ack_arrivals_[who][static_cast<std::size_t>(s) % kAckHistory];
      if (a.step == s && a.arrived_ns <= deadline_ns) return s;
    }
    return oldest;
  }

  // Tick `step` is due at `deadline_ns`: step - 1 must have been finished by then, else the
  // participant holding the earliest unfinished part of the steps at the deadline overran (ties:
  // the earliest in the causal chain); or the clock did, if it published that step's tick less
  // than half a period before this deadline (the chain had no time to finish it). Judged by when
  // the acknowledgements arrived, not by what has arrived when the ticker gets here: the ticker
  // itself can be late (descheduled on a loaded machine, or blocked in a write to a stalled peer's
  // shared-memory port), and a check made late would charge whoever happens to lag in the catch-up.
  // With step_mutex_ held. Returns false if a hard overrun aborts the run.
  bool check_overrun_locked(std::uint64_t step, std::int64_t deadline_ns) {
    // Step 0 is not judged: its chain opens every writer's first delivery (Fast DDS opens a
    // shared-memory port on the first send), which can take milliseconds once per run.
    std::size_t who = chain_.front();
    std::int64_t held = std::numeric_limits<std::int64_t>::max();
    if (step > 1) {
      for (const std::size_t i : chain_) {
        const std::int64_t finished = finished_by_locked(i, deadline_ns);
        if (finished < held) {
          held = finished;
          who = i;
        }
      }
    }
    if (step <= 1 || held >= static_cast<std::int64_t>(step) - 1) {
      for (std::size_t i = 0; i < overrun_streak_.size(); ++i) end_streak_locked(i, step);
      return true;
    }
    const std::int64_t unfinished = held + 1;
    const TickRecord& tick = tick_records_[static_cast<std::size_t>(unfinished) % kAckHistory];
    // The clock's own overrun if that step's tick left it less than half a period before this
    // deadline (a tick published late, or the catch-up after the ticker was held up). Only the
    // first deadline or two after a late tick: a step still unfinished a period after its tick
    // is its participant's.
    if (tick.step == unfinished && deadline_ns - tick.published_ns < dt_ns_ / 2) {
      who = options_.required.size();
    }
    const std::string& name = slot_name(who);
    {
      std::lock_guard<std::mutex> lock(timing_mutex_);
      ++overruns_[who];
      ++total_overruns_;
    }
    // Consecutive ticks at which `who` held the chain (hard:N counts them).
    for (std::size_t i = 0; i < overrun_streak_.size(); ++i) {
      if (i != who) {
        end_streak_locked(i, step);
      } else if (overrun_streak_[i]++ == 0) {
        streak_start_[i] = step;
      }
    }
    if (const long after = options_.realtime.hard_after(name);
        after > 0 && overrun_streak_[who] >= static_cast<std::uint64_t>(after)) {
      abort_reason_ = name + " overran step " + std::to_string(step - 1) + " (overrun policy hard" +
                      (after > 1 ? ":" + std::to_string(after) + ", " + std::to_string(after) +
                                       " consecutive overruns"
                                 : std::string()) +
                      "): not finished when tick " + std::to_string(step) + " was due (" +
                      std::to_string(dt_ns_ / 1000) + " us per step)";
      return false;
    }
    if (total_overruns_ <= 10 || (total_overruns_ & (total_overruns_ - 1)) == 0) {
      log_->warn("overrun: {} had not finished step {} when tick {} was due ({} overruns so far)",
                 name, step - 1, step, total_overruns_);
    }
    return true;
  }

  // Sleeps until the deadline; with --spin-us, sleeps until spin_us before it and spins the rest
  // (a timer wake-up is late by the machine's scheduling latency, tens of us on a VM).
  void sleep_until_ns(std::int64_t deadline_ns) const {
    const std::int64_t wake_ns =
        deadline_ns - static_cast<std::int64_t>(options_.realtime.spin_us) * 1000;
    timespec ts{static_cast<time_t>(wake_ns / 1'000'000'000),
                static_cast<long>(wake_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    while (options_.realtime.spin_us > 0 && monotonic_ns() < deadline_ns) {
    }
  }

  // Real time: tick k at t0 + k dt on CLOCK_MONOTONIC (absolute deadlines: no drift), whether or
  // not step k - 1 is finished (if not, an overrun). Paused time shifts t0.
  void run_ticker() {
    // The kernel may defer a timer by the thread's slack (50 us by default): ask for 1 ns.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    if (options_.realtime.rt_priority > 0) {
      if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        log_->warn("--rt-priority: mlockall refused ({}); page faults may add jitter",
                   std::strerror(errno));
      }
      sched_param param{};
      param.sched_priority = options_.realtime.rt_priority;
      if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); error != 0) {
        log_->warn("--rt-priority {}: SCHED_FIFO refused ({}); the ticker runs at normal priority",
                   options_.realtime.rt_priority, std::strerror(error));
      } else {
        log_->info("ticker thread: SCHED_FIFO priority {}", options_.realtime.rt_priority);
      }
    }
    std::int64_t t0 = monotonic_ns() + 1'000'000;  // 1 ms for the first deadline to be in time
    auto due = [&](std::uint64_t k) { return t0 + static_cast<std::int64_t>(k) * dt_ns_; };
    for (std::uint64_t k = 0; k <= steps_ && !stop_ticker_.load(); ++k) {
      sleep_until_ns(due(k));
      std::lock_guard<std::mutex> lock(step_mutex_);
      if (stop_ticker_.load() || !abort_reason_.empty()) return;
      if (paused_) {
        // Wait for the resume here (the supervisor publishes PAUSE/RESUME); then shift t0 by the
        // pause, so the deadlines stay dt apart in running time.
        const std::int64_t paused_at = monotonic_ns();
        while (paused_ && !stop_ticker_.load() && abort_reason_.empty()) {
          step_mutex_.unlock();
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
          step_mutex_.lock();
        }
        t0 += monotonic_ns() - paused_at;
        if (stop_ticker_.load() || !abort_reason_.empty()) return;
      }
      if (!check_overrun_locked(k, due(k))) return;
      if (k == steps_) return;  // the last step's deadline: checked, nothing more to tick
      const std::int64_t published_ns = monotonic_ns();
      tick_jitter_.add(published_ns - due(k));
      tick_records_[k % kAckHistory] = {static_cast<std::int64_t>(k), published_ns};
      current_step_ = k;
      last_step_.store(k);
      publish_tick_locked(hil::TICK_STEP, k);
    }
  }

  void fill_timing(hil::ParticipantStatus& status) {
    std::lock_guard<std::mutex> lock(timing_mutex_);
    status.overruns(total_overruns_);
    status.tick_jitter(to_idl(tick_jitter_.stats()));
    status.overruns_by_participant().clear();
    for (std::size_t i = 0; i < reported_slots_locked() && i < 8; ++i) {
      hil::OverrunCount count;
      count.participant(slot_name(i));
      count.overruns(overruns_[i]);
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

  // With step_mutex_ held.
  void publish_tick_locked(hil::TickKind kind, std::uint64_t step) {
    if (kind == hil::TICK_STEP) {
      current_step_ = step;
      step_complete_ = false;
      if (!realtime_) step_started_ns_ = monotonic_ns();  // real time: reset on progress instead
      last_step_.store(step);
    }
    hil::ClockTick tick;
    tick.stamp().run_id(run_id_);
    tick.stamp().step(step);
    tick.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns_);
    tick.kind(kind);
    tick.dt_ns(dt_ns_);
    tick.wall_time_ns(monotonic_ns());
    tick.abort(kind == hil::TICK_STOP && !abort_reason_.empty());
    if (kind == hil::TICK_STEP) tick_writer_.write(tick);
    if (kind != hil::TICK_STEP || step == 0) control_writer_.write(tick);
  }

  std::string matching_summary() const {
    return "endpoint matching: " + std::to_string(control_writer_.matched_count()) + " of " +
           std::to_string(options_.required.size() + rigs_.size()) + " readers of " +
           topics::kControl + ", " + std::to_string(ack_reader_.matched_count()) + " of " +
           std::to_string(acknowledging_.size()) + " writers of " + topics::kAck;
  }

  // Who the run waits for, in words: the participants missing (not seen, or not READY for a
  // reason of their own) first, then those only waiting for their peers. With peers_mutex_ held.
  // Empty if everyone (barrier and rigs) is READY for this run.
  // `detailed` adds what each of the waiting ones waits for (the log; the abort reason is short).
  std::string describe_waiting_locked(bool& error, std::string& error_text, bool detailed) const {
    std::vector<std::string> missing, waiting_only;
    auto look = [&](const std::string& name, const PeerView& peer, const char* what) {
      if (peer.state == hil::STATE_ERROR && peer.seen_ns != 0) {
        error = true;
        error_text = name + " reported an error: " + peer.message;
        return;
      }
      if (peer.seen_ns == 0) {
        // The likeliest cause first (the status message that carries this is 255 characters).
        missing.push_back(name + what + " (not seen on domain " +
                          std::to_string(options_.node.common.domain_id) +
                          ": is it started, with this --domain and a transport that reaches "
                          "this one?)");
      } else if (only_waiting_for_peers(peer)) {
        waiting_only.push_back(detailed ? name + " (" + peer.message + ")" : name);
      } else if (peer.state != hil::STATE_READY || peer.run_id != run_id_) {
        missing.push_back(name + what + " (" + lifecycle_state_name(peer.state) +
                          (peer.message.empty() ? "" : ": " + peer.message) + ")");
      }
    };
    for (std::size_t i = 0; i < peers_.size(); ++i) look(options_.required[i], peers_[i], "");
    for (std::size_t i = 0; i < rig_peers_.size(); ++i)
      look(rigs_[i], rig_peers_[i], " (free-running rig)");
    if (missing.empty() && waiting_only.empty()) return "";
    std::string out = missing.empty() ? std::string("their endpoints to match") : join(missing);
    if (!waiting_only.empty()) out += "; only waiting for their peers: " + join(waiting_only);
    return out;
  }

  bool wait_until_ready() {
    const auto deadline =
        Clock::now() +
        std::chrono::milliseconds(static_cast<std::int64_t>(options_.wait_timeout_s * 1000));
    auto next_notice = Clock::now() + std::chrono::seconds(1);
    while (true) {
      if (Shutdown::requested()) {
        abort_reason_ = "interrupted while waiting for the participants";
        return false;
      }
      std::string waiting, detailed;
      {
        std::lock_guard<std::mutex> lock(peers_mutex_);
        if (!duplicate_.empty()) {
          abort_reason_ = duplicate_;
          return false;
        }
        bool error = false;
        std::string error_text;
        waiting = describe_waiting_locked(error, error_text, false);
        detailed = describe_waiting_locked(error, error_text, true);
        if (error) {
          abort_reason_ = error_text;
          return false;
        }
      }
      const bool matched =
          control_writer_.matched_count() >= options_.required.size() + rigs_.size() &&
          ack_reader_.matched_count() >= acknowledging_.size();
      if (waiting.empty() && matched) return true;
      const auto now = Clock::now();
      if (now >= deadline) {
        if (!waiting.empty()) log_->info("waiting for {}", detailed);
        abort_reason_ = "required participants did not become ready within " +
                        fmt::format("{:g}", options_.wait_timeout_s) +
                        " s: " + (waiting.empty() ? matching_summary() : "waiting for " + waiting);
        return false;
      }
      if (now >= next_notice) {
        log_->info("waiting for {}", waiting.empty() ? matching_summary() : detailed);
        next_notice = now + std::chrono::seconds(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // The watchdog and, when paced or paused, the ticker. Returns the exit status.
  int supervise() {
    const std::int64_t step_timeout_ns = static_cast<std::int64_t>(options_.step_timeout_s * 1e9);
    const std::int64_t lost_ns = 500'000'000;
    while (true) {
      {
        std::lock_guard<std::mutex> lock(step_mutex_);
        if (finished_) break;
        if (!abort_reason_.empty()) break;
        // Pause and resume.
        const int request = g_pause_request.exchange(0);
        if (request > 0 && !paused_) {
          paused_ = true;
          publish_tick_locked(hil::TICK_PAUSE, current_step_);
          set_state(hil::STATE_PAUSED, "");
          log_->info("paused at step {}", current_step_);
        } else if (request < 0 && paused_) {
          paused_ = false;
          publish_tick_locked(hil::TICK_RESUME, current_step_);
          set_state(hil::STATE_RUNNING, "");
          log_->info("resumed at step {}", current_step_);
          step_started_ns_ = monotonic_ns();
        }
        const std::int64_t now = monotonic_ns();
        if (realtime_) {
          if (!paused_ && now - step_started_ns_ > step_timeout_ns) {
            abort_reason_ = "step " + std::to_string(completed_ + 1) + " not completed within " +
                            fmt::format("{:g}", options_.step_timeout_s) +
                            " s: " + options_.required[blocking_participant_locked()] +
                            " has not finished it";
            break;
          }
        } else if (step_complete_ && !paused_) {
          const std::uint64_t next = current_step_ + 1;
          const std::int64_t due =
              options_.rtf > 0 ? start_ns_ + static_cast<std::int64_t>(static_cast<double>(next) *
                                                                       static_cast<double>(dt_ns_) /
                                                                       options_.rtf)
                               : now;
          if (now >= due) publish_tick_locked(hil::TICK_STEP, next);
        } else if (!paused_ && completed_ < static_cast<std::int64_t>(current_step_) &&
                   now - step_started_ns_ > step_timeout_ns) {
          std::vector<std::string> missing;
          for (const auto& name : acknowledging_) {
            if (last_acked_[index_.at(name)] <= completed_) missing.push_back(name);
          }
          abort_reason_ = "step " + std::to_string(completed_ + 1) + " not completed within " +
                          fmt::format("{:g}", options_.step_timeout_s) +
                          " s: no acknowledgement from " + join(missing);
          break;
        }
      }
      if (Shutdown::requested()) {
        std::lock_guard<std::mutex> lock(step_mutex_);
        abort_reason_ = "interrupted by signal " + std::to_string(Shutdown::signal_number());
        interrupted_ = true;
        break;
      }
      {
        std::lock_guard<std::mutex> lock(peers_mutex_);
        const std::int64_t now = monotonic_ns();
        std::string reason = duplicate_;
        // A dead peer can stall the others' heartbeat writes (a write to its shared-memory port
        // blocks until Fast DDS declares the port dead): name the one silent the longest. The
        // free-running rigs are watched the same way: a rig that dies fails the run.
        const PeerView* stalest = nullptr;
        std::string stalest_name;
        auto look = [&](const std::string& name, const PeerView& peer, bool rig) {
          if (peer.state == hil::STATE_ERROR && reason.empty()) {
            reason =
                name + (rig ? " (free-running rig)" : "") + " reported an error: " + peer.message;
          } else if (now - peer.seen_ns > lost_ns &&
                     (stalest == nullptr || peer.seen_ns < stalest->seen_ns)) {
            stalest = &peer;
            stalest_name = name + (rig ? " (free-running rig)" : "");
          }
          if (reason.empty() && peer.stale_inputs > 0 && options_.realtime.stale_hard(name)) {
            reason = name + " used a stale input at " + std::to_string(peer.stale_inputs) +
                     " step(s) (older than " + std::to_string(peer.input_max_age_ns / 1000) +
                     " us; stale policy hard)";
          }
        };
        for (std::size_t i = 0; i < peers_.size(); ++i)
          look(options_.required[i], peers_[i], false);
        for (std::size_t i = 0; i < rig_peers_.size(); ++i) look(rigs_[i], rig_peers_[i], true);
        if (reason.empty() && stalest != nullptr) {
          reason = stalest_name + " lost: no heartbeat for " +
                   std::to_string((now - stalest->seen_ns) / 1'000'000) + " ms (pid " +
                   std::to_string(stalest->pid) + " on " + stalest->host + ")";
        }
        if (!reason.empty()) {
          std::lock_guard<std::mutex> step_lock(step_mutex_);
          if (!finished_) {
            abort_reason_ = reason;
            break;
          }
        }
      }
      // Fine-grained while paced (tick deadlines), coarse otherwise.
      std::this_thread::sleep_for(options_.rtf > 0 && !realtime_ ? std::chrono::microseconds(100)
                                                                 : std::chrono::milliseconds(2));
    }
    std::lock_guard<std::mutex> lock(step_mutex_);
    if (!abort_reason_.empty()) {
      log_->error("run aborted at step {}: {}", current_step_, abort_reason_);
      publish_tick_locked(hil::TICK_STOP, current_step_);
      set_state(hil::STATE_ERROR, abort_reason_);
      return interrupted_ ? kExitInterrupted : kExitFailure;
    }
    const double wall_s = static_cast<double>(monotonic_ns() - start_ns_) * 1e-9;
    log_->info("run complete: {} steps in {:.3f} s ({:.0f} steps/s)", steps_, wall_s,
               static_cast<double>(steps_) / wall_s);
    if (realtime_) {
      // The last step's deadline (tick `steps`) is checked by the ticker; let it pass.
      stop_ticker_.store(false);
      step_mutex_.unlock();
      ticker_.join();
      step_mutex_.lock();
      const auto jitter = tick_jitter_.stats();
      log_->info("real time: {} overruns ({}); tick jitter p50 {} us, p99 {} us, max {} us",
                 total_overruns_, describe_overruns(), jitter.p50_ns / 1000, jitter.p99_ns / 1000,
                 jitter.max_ns / 1000);
    }
    publish_tick_locked(hil::TICK_STOP, current_step_);
    set_state(hil::STATE_FINISHED, "");
    wait_for_finished();
    return kExitOk;
  }

  // Gives the participants a bounded moment to see TICK_STOP before this participant disappears.
  void wait_for_finished() {
    const auto deadline = Clock::now() + std::chrono::seconds(3);
    while (Clock::now() < deadline) {
      bool all = true;
      {
        std::lock_guard<std::mutex> lock(peers_mutex_);
        for (const auto& peer : peers_) all = all && peer.state == hil::STATE_FINISHED;
      }
      if (all) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    log_->warn("not every participant reported FINISHED within 3 s of the stop");
  }

  int finish_with_error() {
    log_->error("{}", abort_reason_);
    {
      std::lock_guard<std::mutex> lock(step_mutex_);
      publish_tick_locked(hil::TICK_STOP, 0);
    }
    set_state(hil::STATE_ERROR, abort_reason_);
    return Shutdown::requested() ? kExitInterrupted : kExitFailure;
  }

  void set_state(hil::LifecycleState state, const std::string& message) {
    status_->set_state(state, message);
  }

  std::string describe_overruns() {
    std::lock_guard<std::mutex> lock(timing_mutex_);
    std::string out;
    for (std::size_t i = 0; i < reported_slots_locked(); ++i) {
      out += (out.empty() ? "" : ", ") + slot_name(i) + " " + std::to_string(overruns_[i]);
    }
    return out;
  }

  const ClockOptions options_;
  const Scenario& scenario_;
  std::shared_ptr<spdlog::logger> log_;
  const std::uint64_t steps_;
  const std::int64_t dt_ns_;
  std::uint64_t run_id_ = 0;
  std::map<std::string, std::size_t> index_;  // position in options_.required
  std::vector<std::string> acknowledging_;
  std::vector<std::size_t> acknowledging_index_;  // their positions in options_.required
  std::unique_ptr<hdds::Participant> participant_;
  hdds::Writer<hil::RunConfig, hil::RunConfigPubSubType> config_writer_;
  hdds::Writer<hil::ClockTick, hil::ClockTickPubSubType> tick_writer_;
  hdds::Writer<hil::ClockTick, hil::ClockTickPubSubType> control_writer_;
  hdds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
  hdds::Reader<hil::StepAck, hil::StepAckPubSubType> ack_reader_;

  std::mutex peers_mutex_;
  std::vector<PeerView> peers_;
  std::vector<std::string> rigs_;  // free-running rigs: READY before tick 0, heartbeats watched
  std::map<std::string, std::size_t> rig_index_;
  std::vector<PeerView> rig_peers_;
  std::string duplicate_;  // "two participants named ..." (peers_mutex_)

  std::mutex step_mutex_;
  std::uint64_t current_step_ = 0;  // the last step ticked (lockstep: granted)
  std::int64_t window_ = 1;         // lockstep grant window (1 when paced by --rtf)
  bool step_complete_ = false;
  bool finished_ = false;
  bool paused_ = false;
  bool interrupted_ = false;
  std::int64_t step_started_ns_ = 0;
  std::int64_t start_ns_ = 0;
  std::string abort_reason_;
  std::atomic<std::uint64_t> last_step_{0};

  // Real-time mode.
  bool realtime_ = false;
  std::vector<std::int64_t> last_acked_;  // per participant; -1 none (step_mutex_)
  std::int64_t completed_ = -1;           // last step finished by all (step_mutex_)
  std::vector<std::size_t> chain_;
  // When each acknowledgement of the last kAckHistory steps arrived, per participant (step_mutex_).
  struct AckArrival {
    std::int64_t step = -1;
    std::int64_t arrived_ns = 0;
  };
  static constexpr std::size_t kAckHistory = 4096;
  static constexpr std::int64_t kHistorySteps = static_cast<std::int64_t>(kAckHistory);
  std::vector<std::vector<AckArrival>> ack_arrivals_;
  // When the ticker published each of the last kAckHistory ticks (step_mutex_).
  struct TickRecord {
    std::int64_t step = -1;
    std::int64_t published_ns = 0;
  };
  std::vector<TickRecord> tick_records_ = std::vector<TickRecord>(kAckHistory);
  std::thread ticker_;
  std::atomic<bool> stop_ticker_{false};
  std::mutex timing_mutex_;  // never held while calling into the status publisher
  std::vector<std::uint64_t> overruns_;
  std::vector<std::uint64_t> overrun_streak_;  // consecutive overruns (step_mutex_)
  std::vector<std::uint64_t> streak_start_;    // the tick each streak began
  std::uint64_t total_overruns_ = 0;
  SharedDurationHistogram tick_jitter_;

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
      ClockMaster master(options, scenario, log);
      status = master.run();
      exit_if_teardown_hangs(status);
    }  // ~ClockMaster deletes (or retires) the participant
    log->info("exit {}", status);
    if (hdds::participants_retired()) exit_skipping_teardown(status);
    return status;
  } catch (const ScenarioError& e) {
    log->error("{}", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailure;
  }
}
