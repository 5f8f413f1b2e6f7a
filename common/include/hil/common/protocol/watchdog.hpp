// The timed rules of the step protocol (docs/lockstep.md "Faults", docs/rig-integration.md),
// without DDS and without a clock of their own: each takes the time it is asked at (monotonic ns),
// so the unit tests drive them in virtual time and every binding (Fast DDS, Cyclone) applies the
// same rule. A participant's heartbeat thread asks them every 10 ms.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <string>

namespace hil::common::protocol {

// The clock's heartbeat, once seen after the configuration was accepted (the wait for the peers
// included), must keep coming: "" while it does (or while there is no run to lose), else why the
// run fails ("lost the clock: no heartbeat for 612 ms").
std::string clock_lost(std::int64_t last_seen_ns, std::int64_t now_ns, std::int64_t peer_lost_ns,
                       bool in_run);

// Cumulative acknowledgements ("done through k", docs/lockstep.md "The grant window"): whether the
// ack of `step` is published. The clock grants again once every acknowledging participant is at
// least g - floor(W/2), so only the steps from there on are acked: the one the grant waits for is
// among them whatever grant this participant holds (it holds g' <= g, and k >= g' - floor(W/2)
// includes k = g - floor(W/2)); a failed step and every step in real time are always published.
inline bool ack_due(std::uint64_t step, bool ok, std::uint64_t grant_window, bool realtime,
                    std::uint64_t latest_grant) {
  const std::uint64_t half_window = grant_window / 2;
  return !(ok && half_window > 0 && !realtime && step + half_window < latest_grant);
}

// The wall clock of a free-running rig: period n is due at t0 + n dt (absolute deadlines, no
// drift). A period that ends after the next deadline has overrun: the deadlines already missed are
// skipped, so n dt stays the rig's wall time since t0.
struct PeriodClock {
  std::int64_t t0_ns = 0;
  std::int64_t dt_ns = 1;
  std::int64_t deadline(std::uint64_t n) const {
    return t0_ns + static_cast<std::int64_t>(n) * dt_ns;
  }
  struct Next {
    std::uint64_t n;       // the next period to run
    std::uint64_t missed;  // deadlines skipped (overruns)
  };
  // After period n ended at `end_ns`.
  Next after(std::uint64_t n, std::int64_t end_ns) const {
    const auto next = static_cast<std::uint64_t>((end_ns - t0_ns) / dt_ns) + 1;
    return Next{std::max(n + 1, next), next > n + 1 ? next - n - 1 : 0};
  }
};

// The watchdog of a latest-sample input (a free-running rig's samples): a step that uses a sample
// older than the limit counts as stale; no new sample for the silence limit while the run is
// running fails the run, naming the writer. Counted from tick 0 (or the resume), so a rig that
// never published is caught too; not while paused. Arrivals and uses come from listener threads,
// the silence check from the heartbeat thread: the counters are atomic.
class LatestInputWatchdog {
 public:
  // Arms the watchdog for `topic` from `writer` (a role name): stale beyond max_age_ns, silent
  // beyond silence_ns (<= 0: never). Call once, before the run starts.
  void arm(const char* topic, std::string writer, std::int64_t max_age_ns, std::int64_t silence_ns);
  bool armed() const { return topic_ != nullptr; }
  const char* topic() const { return topic_ != nullptr ? topic_ : "input"; }
  const std::string& writer() const { return writer_; }
  std::int64_t max_age_ns() const { return max_age_ns_; }
  std::int64_t silence_ns() const { return silence_ns_; }

  // A sample of the input was accepted.
  void arrived(std::int64_t arrival_ns) { arrival_ns_.store(arrival_ns); }
  // Tick 0 or a resume: silence counts from here.
  void watch_from(std::int64_t now_ns) { watch_from_ns_.store(now_ns); }

  // A step used the latest sample, which arrived at `arrival_ns`.
  struct Use {
    std::int64_t age_ns = 0;
    bool stale = false;
    std::uint64_t stale_count = 0;  // stale steps so far, this one included
    // Whether to log it (the first few, then at powers of two) and publish at once (the first:
    // a hard stale policy, the clock's, then aborts within a step or two).
    bool log = false;
    bool publish_now = false;
  };
  Use used(std::int64_t arrival_ns, std::int64_t now_ns);
  // The log line of a stale use.
  std::string stale_message(const Use& use) const;
  std::uint64_t stale_inputs() const { return stale_.load(); }

  // "" unless the input has been silent beyond the limit while `running`, else why the run fails.
  std::string silence(std::int64_t now_ns, bool running) const;

 private:
  const char* topic_ = nullptr;
  std::string writer_;
  std::int64_t max_age_ns_ = 0;
  std::int64_t silence_ns_ = 0;
  std::atomic<std::int64_t> arrival_ns_{0};     // the latest sample's arrival
  std::atomic<std::int64_t> watch_from_ns_{0};  // tick 0 or the resume
  std::atomic<std::uint64_t> stale_{0};
};

}  // namespace hil::common::protocol
