// hil-monitor watch: the loop at a glance, refreshed every --period-s: the latest values, the
// rate, every participant's state and the live control metrics.
#include <chrono>
#include <cstdio>
#include <mutex>

#include <spdlog/fmt/fmt.h>

#include "hil/monitor/format.hpp"
#include "hil/monitor/loop_tap.hpp"
#include "hil/monitor/observer.hpp"
#include "live_commands.hpp"

namespace hil::monitor {

using namespace hil::common;

// The loop at a glance: the latest sample of each per-step topic, the rate, every participant's
// state. Reads only the latest (best effort, no queue to drain), so it keeps up at any speed.
// A "full" refresh (what --count counts) shows the whole loop: a step newer than the previous
// full refresh's, from all three per-step topics, at least one whole step in the metrics window,
// and a status from the clock and from every participant the run configuration names in its
// barrier.
int run_watch(const NodeOptions& options, double duration_s, double period_s, bool plain,
              double window_s, std::uint64_t count) {
  auto participant = hil::monitor::make_observer_participant(options);
  hil::monitor::LoopMetricsOptions metrics_options;
  metrics_options.window_s = window_s;
  std::mutex metrics_mutex;
  hil::monitor::LoopMetrics metrics(metrics_options);
  std::uint64_t newest = 0;
  // The metrics need every step of the window; the join gives whole steps (those whose three
  // samples all reached the monitor) and counts the others.
  hil::monitor::LoopTap tap(*participant, [&](const hil::monitor::LoopSample& sample) {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    if (sample.step < newest) metrics.reset();  // a new run on the domain
    newest = sample.step;
    metrics.add(sample);
  });
  constexpr double kDeg = 57.29577951308232;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t last_step = 0;
  bool have_last = false;
  auto last_time = start;
  bool seen = false;
  std::uint64_t full_refreshes = 0, last_full_step = 0;
  while (!Shutdown::requested()) {
    if (!sleep_interruptible(std::chrono::milliseconds(static_cast<long>(period_s * 1000)))) break;
    unsigned parts = 0;
    const hil::monitor::LoopSample x = tap.latest(&parts);
    const auto peers = tap.participants();
    const auto config = tap.run_config();
    hil::monitor::LoopMetricsSnapshot snapshot;
    {
      std::lock_guard<std::mutex> lock(metrics_mutex);
      snapshot = metrics.snapshot();
    }
    const bool have_diag = (parts & 2u) != 0;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - last_time).count();
    // The rate needs a step seen at the previous refresh.
    const double rate = have_last && elapsed > 0 && x.step >= last_step
                            ? static_cast<double>(x.step - last_step) / elapsed
                            : 0.0;
    last_step = x.step;
    have_last = have_diag;
    last_time = now;
    seen = seen || parts != 0 || !peers.empty();
    const std::int64_t dt_ns = config ? config->dt_ns() : 0;
    std::string text = fmt::format(
        "step {}  t {:.3f} s  gamma_d {:+.3f} deg  gamma {:+.3f} deg  e {:+.3f} deg  u {:+.3f} "
        "deg  delta {:+.3f} deg  zeta {:+.3f}  N(zeta) {:+.3f}  |  {:.0f} steps/s  rtf {:.2f}",
        x.step, x.t_s, x.gamma_d_rad * kDeg, x.gamma_rad * kDeg,
        (x.gamma_rad - x.gamma_d_rad) * kDeg, x.u_rad * kDeg, x.delta_rad * kDeg, x.zeta,
        x.nussbaum, rate, dt_ns > 0 ? rate * static_cast<double>(dt_ns) * 1e-9 : 0.0);
    std::string states;
    for (const auto& [name, peer] : peers) {
      states += fmt::format("{}{} {}", states.empty() ? "" : ", ", name,
                            lifecycle_state_name(peer.state()));
      if (name == names::kClock) text += fmt::format("  overruns {}", peer.overruns());
    }
    text += "  |  " + (states.empty() ? std::string("no participant seen") : states);
    const std::string metrics_text = hil::monitor::format(snapshot);
    // The clock too: it is in every run, and its status carries the overruns shown above.
    bool everyone = config.has_value() && peers.count(names::kClock) > 0;
    if (config) {
      for (const auto& name : config->required())
        everyone = everyone && peers.count(name.to_string()) > 0;
    }
    if (parts == 7u && snapshot.steps > 0 && everyone &&
        (full_refreshes == 0 || x.step > last_full_step)) {
      ++full_refreshes;
      last_full_step = x.step;
    }
    if (plain) {
      std::printf("watch: %s\nwatch: %s\n", text.c_str(), metrics_text.c_str());
    } else {
      std::printf("\033[H\033[2J%s\n%s\n", text.c_str(), metrics_text.c_str());  // one screen
    }
    std::fflush(stdout);
    if (count != 0 && full_refreshes >= count) break;
    if (duration_s > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(duration_s)) {
      break;
    }
  }
  if (tap.steps_dropped() > 0) {
    std::fprintf(stderr,
                 "hil-monitor: %llu step(s) not whole at the monitor (left out of the "
                 "metrics), %llu joined\n",
                 static_cast<unsigned long long>(tap.steps_dropped()),
                 static_cast<unsigned long long>(tap.steps_joined()));
  }
  if (!seen) {
    std::fprintf(stderr, "hil-monitor: nothing seen on domain %d\n", options.common.domain_id);
    return kExitFailure;
  }
  if (count != 0 && full_refreshes < count && !Shutdown::requested()) {
    std::fprintf(stderr, "hil-monitor: %llu of %llu full refreshes (domain %d)\n",
                 static_cast<unsigned long long>(full_refreshes),
                 static_cast<unsigned long long>(count), options.common.domain_id);
    return kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

}  // namespace hil::monitor
