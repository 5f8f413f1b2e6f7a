// The free-running side of the node runtime (node.hpp): a rig on its own wall clock (the period
// thread, protocol::PeriodClock), the watchdog of the latest-sample input its consumers step on,
// and the stamp check of a rig's samples.
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <thread>

#include "hil/framework/node.hpp"

namespace hil::common {

void NodeRuntime::watch_latest_input(const char* topic, const std::string& writer,
                                     double max_age_periods, double silence_s) {
  input_watchdog_.arm(
      topic, writer,
      static_cast<std::int64_t>(max_age_periods * static_cast<double>(run_config_.dt_ns())),
      static_cast<std::int64_t>(silence_s * 1e9));
  log_->info("watchdog: {} from {}: stale beyond {} us, silence beyond {} ms fails the run", topic,
             writer, input_watchdog_.max_age_ns() / 1000, input_watchdog_.silence_ns() / 1'000'000);
}

void NodeRuntime::latest_input_arrived(std::int64_t arrival_ns) {
  input_watchdog_.arrived(arrival_ns);
}

void NodeRuntime::latest_input_used(std::int64_t arrival_ns, std::int64_t now_ns) {
  const protocol::LatestInputWatchdog::Use use = input_watchdog_.used(arrival_ns, now_ns);
  input_age_.add(use.age_ns);
  if (use.publish_now) status_->publish();
  if (use.log) log_->warn("{}", input_watchdog_.stale_message(use));
}

void NodeRuntime::check_latest_input() {
  // A rig that stops publishing (frozen, dead, unplugged) while the run goes on: the run fails
  // within watchdog.rig_silence_s, naming it (protocol::LatestInputWatchdog).
  if (!input_watchdog_.armed() || ended_.load()) return;
  const std::string silent =
      input_watchdog_.silence(monotonic_ns(), phase() == LifecyclePhase::kRunning);
  if (!silent.empty()) fail(silent);
}

bool NodeRuntime::free_running(const std::string& participant) const {
  for (const auto& who : run_config_.free_running()) {
    if (who.to_string() == participant) return true;
  }
  return false;
}

void NodeRuntime::start_free_running(std::function<void(std::uint64_t n)> period) {
  free_running_thread_ = std::thread([this, period = std::move(period)] {
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);  // wake at the deadline, not up to 50 us later
    const std::int64_t dt_ns = run_config_.dt_ns();
    // The run starts with tick 0; the rig's own time starts there. (Not "state == RUNNING": the
    // state can be PAUSED by then, and a test of the state raced a late READY once.)
    while (!stop_free_running_.load() && !ended_.load() && !started()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const protocol::PeriodClock clock{monotonic_ns(), dt_ns};
    std::uint64_t n = 0;
    while (!stop_free_running_.load() && !ended_.load()) {
      const std::int64_t deadline = clock.deadline(n);
      timespec ts{static_cast<time_t>(deadline / 1'000'000'000),
                  static_cast<long>(deadline % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      if (stop_free_running_.load() || ended_.load()) break;
      if (phase() == LifecyclePhase::kRunning) {
        const auto start = monotonic_ns();
        period(n);
        const auto end = monotonic_ns();
        compute_.add(end - start);
        last_step_.store(n);
        // Skip the deadlines already missed: n dt stays the rig's wall time since t0.
        const protocol::PeriodClock::Next next = clock.after(n, end);
        if (next.missed > 0) rig_overruns_.fetch_add(next.missed);
        n = next.n;
      } else {
        ++n;  // paused: the rig's clock goes on, nothing is computed
      }
    }
  });
}

bool NodeRuntime::accept_rig_stamp(const hil::StepStamp& stamp, const char* topic,
                                   const dds::SampleInfo& info,
                                   std::optional<std::uint64_t> last_step) {
  return judge_stamp(protocol::check_rig_stamp({stamp.run_id(), stamp.step(), stamp.t_ns()},
                                               run_id_.load(), last_step),
                     topic, info);
}

}  // namespace hil::common
