// The clock master's logic (docs/lockstep.md, docs/realtime.md), without DDS, threads of its own
// (but the real-time ticker's) or a clock of its own: the ports below are DDS and CLOCK_MONOTONIC
// in hil-clock, and fakes in the unit tests (tests/clock), which drive grants, acks, pause, resume,
// stop, stalls and dead peers in virtual time.
//
// Lockstep, as fast as possible: TICK_STEP k grants every step <= k. The clock grants through
// completed + W once at most floor(W/2) granted steps are still unacknowledged; a step is completed
// when every acknowledging participant acknowledged it. Paced (--rtf) and paused runs grant one
// step at a time from supervise(). Real time: tick k goes out at t0 + k dt whether or not step k -
// 1 is finished; an unfinished step at the next deadline is an overrun, charged to the participant
// that held the earliest unfinished part of it when the deadline passed (ack arrival times), or to
// the clock if it published that step's tick less than half a period before the deadline.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/logger.h>

#include "hil/common/lifecycle.hpp"
#include "hil/common/timing.hpp"
#include "hil/common/trust.hpp"

namespace hil::clock {

using common::LifecyclePhase;

enum class TickKind : std::uint8_t { kStep, kPause, kResume, kStop };

// What the clock reads of a participant's heartbeat (hil/participant/status).
struct PeerStatus {
  std::string name;
  std::uint64_t run_id = 0;  // 0: the participant has accepted no run configuration yet
  LifecyclePhase state = LifecyclePhase::kStarting;
  std::string message;
  std::string host;
  std::int32_t pid = 0;
  std::uint64_t stale_inputs = 0;  // steps computed from a stale rig sample (its watchdog)
  std::int64_t input_max_age_ns = 0;
  // The GUID prefix of the status's writer: its DDS participant (all zero in tests that do not
  // care). Two prefixes claiming one role are two participants; acks must come from the prefix
  // whose status made it a participant of the run.
  common::GuidPrefix prefix{};
};

// One acknowledgement (hil/clock/ack): `participant` finished step `step` (ok) or could not.
struct StepAckSample {
  std::string participant;
  std::uint64_t run_id = 0;
  std::uint64_t step = 0;
  bool ok = true;
  // The writer's GUID, for the log: called only when the ack is rejected (formatting a GUID on
  // every ack would be work on the step's path for nothing), during on_ack.
  std::function<std::string()> writer;
  common::GuidPrefix prefix{};          // the writer's participant (PeerStatus::prefix)
  common::RejectionLog::Writer guid{};  // the writer, as the rejection log keys it
};

// The clock's side of the DDS domain.
class ClockTransport {
 public:
  virtual ~ClockTransport() = default;
  // A TICK_STEP goes to hil/clock/tick (step 0 also to hil/clock/control, the start); pause,
  // resume and stop go to hil/clock/control. `abort`: a TICK_STOP that ends the run in error.
  virtual void publish_tick(TickKind kind, std::uint64_t step, bool abort) = 0;
  // The clock's own lifecycle state, in its heartbeat.
  virtual void set_state(LifecyclePhase state, const std::string& message) = 0;
  // Whether every reader of hil/clock/control and every writer of hil/clock/ack of the run is
  // matched; and the counts, in words, for a timeout.
  virtual bool endpoints_matched() const = 0;
  virtual std::string matching_summary() const = 0;
};

// Time and the process's signals.
class ClockEnvironment {
 public:
  virtual ~ClockEnvironment() = default;
  virtual std::int64_t now_ns() = 0;                       // monotonic
  virtual void sleep_until_ns(std::int64_t deadline) = 0;  // absolute, monotonic
  virtual void sleep_for_ns(std::int64_t duration) = 0;
  // +1 pause, -1 resume, 0 nothing (taken: the next call returns 0 until another request).
  virtual int take_pause_request() = 0;
  // The signal that asked this process to stop (SIGINT, SIGTERM), 0 if none.
  virtual int interrupt_signal() = 0;
};

struct ClockSettings {
  std::uint64_t run_id = 1;
  std::uint64_t steps = 0;
  std::int64_t dt_ns = 0;
  std::int32_t domain_id = 0;  // only for messages ("not seen on domain N")
  // The barrier (sorted, no free-running rig among them) and the free-running rigs of a real-time
  // run (READY before tick 0 and watched, but outside the barrier).
  std::vector<std::string> required;
  std::vector<std::string> free_running;
  bool realtime = false;
  double rtf = 0.0;         // lockstep pacing; 0: as fast as possible
  std::int64_t window = 4;  // lockstep grant window W (1 when paced or in real time)
  double wait_timeout_s = 15.0;
  double step_timeout_s = 2.0;
  std::int64_t peer_lost_ns = 500'000'000;  // a heartbeat older than this: the peer is lost
  // Real-time overrun policy: N consecutive overruns of a participant (or "clock") abort the run;
  // absent or 0: soft.
  std::map<std::string, long> hard_after;
  // Participants whose stale rig input (ParticipantStatus.stale_inputs > 0) aborts the run.
  std::set<std::string> stale_hard;
};

// A copy of the real-time counters, for the clock's heartbeat and the end-of-run log.
struct ClockTiming {
  std::uint64_t total_overruns = 0;
  common::TimingStats tick_jitter;
  // Per participant in the barrier, in ClockSettings::required order, then "clock" if the clock
  // itself overran.
  std::vector<std::pair<std::string, std::uint64_t>> overruns;
};

class ClockCore {
 public:
  // The ports must outlive the core. `ticker_setup` runs first on the real-time ticker thread (its
  // scheduling policy).
  ClockCore(ClockSettings settings, ClockTransport& transport, ClockEnvironment& environment,
            std::shared_ptr<spdlog::logger> log, std::function<void()> ticker_setup = {});
  ~ClockCore();
  ClockCore(const ClockCore&) = delete;
  ClockCore& operator=(const ClockCore&) = delete;

  // The acknowledging participants: the ends of a step's causal chain (the plant and the
  // recorders, everyone else in the barrier but actuator and controller); everyone without a plant
  // in the barrier, and in real time (the clock must tell who overran).
  const std::vector<std::string>& acknowledging() const { return acknowledging_; }
  std::int64_t window() const { return window_; }

  // Inputs, from any thread (DDS listeners). `arrived_ns`: when the sample arrived, taken before
  // any lock (the ticker holds the lock while it publishes, and a publish can block).
  void on_status(const PeerStatus& status);
  void on_ack(const StepAckSample& ack, std::int64_t arrived_ns);

  // The whole run, as hil-clock does it: wait for READY, start, supervise (real time: with the
  // ticker on a thread of its own). Returns the exit status (0, 1, or 130 if interrupted).
  int run();

  // The same in parts, for tests that drive the ticker on their own thread.
  bool wait_until_ready();  // false: why in abort_reason()
  void start();             // RUNNING; lockstep: tick 0 and the window's first grants
  void run_ticker();        // real time: ticks until the last deadline, an abort or stop
  int supervise();          // the watchdog, pause/resume and pacing, until the end
  int finish_with_error();  // after a failed wait: TICK_STOP, ERROR

  std::string abort_reason() const;
  std::uint64_t last_step() const { return last_step_.load(); }
  // Acks not used (another run, a step out of order, a writer not the participant it names).
  const common::RejectionLog& rejections() const { return rejections_; }
  // The rejections since the last summary, in words, or "" (at most one a second: the heartbeat
  // calls it on every turn).
  std::string take_rejection_summary(std::int64_t now_ns) {
    return rejections_.take_summary(now_ns);
  }
  ClockTiming timing() const;

 private:
  struct PeerView {
    std::int64_t seen_ns = 0;  // monotonic ns of the last heartbeat (0: never seen)
    LifecyclePhase state = LifecyclePhase::kStarting;
    std::uint64_t run_id = 0;
    std::string message;
    std::string host;
    std::int32_t pid = 0;
    std::uint64_t stale_inputs = 0;
    std::int64_t input_max_age_ns = 0;
    common::GuidPrefix prefix{};
  };
  struct AckArrival {
    std::int64_t step = -1;
    std::int64_t arrived_ns = 0;
  };
  struct TickRecord {
    std::int64_t step = -1;
    std::int64_t published_ns = 0;
  };

  // Counts a rejected ack; logs it in full if it is the first of its writer and reason.
  void reject_ack(const StepAckSample& ack, common::RejectReason reason,
                  const std::function<std::string()>& why);
  void on_lockstep_ack_locked(std::size_t who, const StepAckSample& ack);
  void on_realtime_ack_locked(std::size_t who, const StepAckSample& ack, std::int64_t arrived_ns);
  void grant_locked();
  // supervise() in parts (clock_run.cpp says what each does).
  bool watch_once();
  void apply_pause_request_locked();
  bool advance_step_locked();
  bool peers_failed();
  int end_of_run();
  std::int64_t completed_step_locked() const;
  std::vector<std::size_t> causal_chain() const;
  void end_streak_locked(std::size_t slot, std::uint64_t step);
  const std::string& slot_name(std::size_t slot) const;
  std::size_t reported_slots_locked() const;
  std::size_t blocking_participant_locked() const;
  std::int64_t finished_by_locked(std::size_t who, std::int64_t deadline_ns) const;
  bool check_overrun_locked(std::uint64_t step, std::int64_t deadline_ns);
  void publish_tick_locked(TickKind kind, std::uint64_t step);
  std::string describe_waiting_locked(bool& error, std::string& error_text, bool detailed) const;
  std::string describe_overruns() const;
  long hard_after(const std::string& name) const;

  const ClockSettings settings_;
  ClockTransport& transport_;
  ClockEnvironment& env_;
  std::shared_ptr<spdlog::logger> log_;
  const std::function<void()> ticker_setup_;
  std::map<std::string, std::size_t> index_;  // position in settings_.required
  std::vector<std::string> acknowledging_;
  std::vector<std::size_t> acknowledging_index_;  // their positions in settings_.required
  std::int64_t window_ = 1;

  mutable std::mutex peers_mutex_;
  std::vector<PeerView> peers_;
  std::map<std::string, std::size_t> rig_index_;
  std::vector<PeerView> rig_peers_;
  std::string duplicate_;  // "two participants named ..."
  common::RejectionLog rejections_;

  mutable std::mutex step_mutex_;
  std::uint64_t current_step_ = 0;  // the last step ticked (lockstep: granted)
  bool step_complete_ = false;      // paced or paused: the granted step is complete
  bool finished_ = false;
  bool paused_ = false;
  bool interrupted_ = false;
  std::int64_t step_started_ns_ = 0;  // the step timeout counts from here
  std::int64_t start_ns_ = 0;
  std::string abort_reason_;
  std::atomic<std::uint64_t> last_step_{0};
  std::vector<std::int64_t> last_acked_;  // per participant; -1 none
  std::int64_t completed_ = -1;           // last step finished by all acknowledging participants
  std::vector<std::size_t> chain_;

  // Real time. When each acknowledgement of the last kAckHistory steps arrived, per participant,
  // and when the ticker published each of the last kAckHistory ticks (step_mutex_).
  static constexpr std::size_t kAckHistory = 4096;
  static constexpr std::int64_t kHistorySteps = static_cast<std::int64_t>(kAckHistory);
  std::vector<std::vector<AckArrival>> ack_arrivals_;
  std::vector<TickRecord> tick_records_;
  std::thread ticker_;
  std::atomic<bool> stop_ticker_{false};
  mutable std::mutex timing_mutex_;  // never held while calling a port
  // One slot per participant in the barrier, and the clock's own (the last).
  std::vector<std::uint64_t> overruns_;
  std::vector<std::uint64_t> overrun_streak_;  // consecutive overruns (step_mutex_)
  std::vector<std::uint64_t> streak_start_;    // the tick each streak began
  std::uint64_t total_overruns_ = 0;
  common::SharedDurationHistogram tick_jitter_;
};

}  // namespace hil::clock
