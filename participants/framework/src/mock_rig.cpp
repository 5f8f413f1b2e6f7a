#include "hil/framework/mock_rig.hpp"

#include <time.h>

#include <cerrno>
#include <csignal>

namespace hil::common {

void MockRig::die_if_due(std::uint64_t n, std::int64_t dt_ns, spdlog::logger& log) const {
  if (die_at_ns < 0 || static_cast<std::int64_t>(n) * dt_ns < die_at_ns) return;
  log.warn("mock rig: dying at period {} (--mock-die-at-s)", n);
  log.flush();
  std::raise(SIGKILL);  // a rig that dies: no status, no goodbye
}

bool MockRig::publishes(std::uint64_t n, std::int64_t dt_ns, spdlog::logger& log) {
  const std::int64_t t = static_cast<std::int64_t>(n) * dt_ns;
  if (freeze_at_ns >= 0 && t >= freeze_at_ns) {
    if (!frozen_) log.warn("mock rig: frozen from period {} (--mock-freeze-at-s)", n);
    frozen_ = true;  // alive (heartbeat goes on) but publishing nothing: a frozen rig
    return false;
  }
  if (stall_at_ns >= 0 && t >= stall_at_ns && t < stall_at_ns + stall_ns) {
    if (!stalled_) log.warn("mock rig: stalled from period {} (--mock-stall-at-s)", n);
    stalled_ = true;
    return false;  // a hiccup: nothing published for stall_ms, then the rig goes on
  }
  return !(drop_every > 0 && n % drop_every == drop_every - 1);  // every Nth dropped
}

void MockRig::delay(std::int64_t period_start_ns) {
  if (latency_ns <= 0 && jitter_ns <= 0) return;
  // The rig's own latency: the sample leaves latency + U(0, jitter) after the period began.
  const std::int64_t jitter =
      jitter_ns > 0 ? std::uniform_int_distribution<std::int64_t>(0, jitter_ns)(random_) : 0;
  const std::int64_t until = period_start_ns + latency_ns + jitter;
  timespec ts{static_cast<time_t>(until / 1'000'000'000), static_cast<long>(until % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

MockRig MockRigOptions::rig() const {
  MockRig m;
  m.latency_ns = static_cast<std::int64_t>(latency_us * 1e3);
  m.jitter_ns = static_cast<std::int64_t>(jitter_us * 1e3);
  m.drop_every = drop_every;
  m.freeze_at_ns = freeze_at_s < 0 ? -1 : static_cast<std::int64_t>(freeze_at_s * 1e9);
  m.die_at_ns = die_at_s < 0 ? -1 : static_cast<std::int64_t>(die_at_s * 1e9);
  m.stall_at_ns = stall_at_s < 0 ? -1 : static_cast<std::int64_t>(stall_at_s * 1e9);
  m.stall_ns = static_cast<std::int64_t>(stall_ms * 1e6);
  return m;
}

void add_mock_rig_options(CLI::App& app, MockRigOptions& mock) {
  auto* group = app.add_option_group("mock rig",
                                     "faults of a free-running participant standing in for a rig "
                                     "(tests, docs/rig-integration.md)");
  group
      ->add_option("--mock-latency-us", mock.latency_us,
                   "each sample is published this long after its period began")
      ->check(CLI::Range(0.0, 1e6));
  group
      ->add_option("--mock-jitter-us", mock.jitter_us,
                   "plus a uniform random 0..this (seeded: the same every run)")
      ->check(CLI::Range(0.0, 1e6));
  group->add_option("--mock-drop-every", mock.drop_every, "every Nth period publishes nothing")
      ->check(CLI::Range(static_cast<std::uint64_t>(2), static_cast<std::uint64_t>(1000000)));
  group
      ->add_option("--mock-freeze-at-s", mock.freeze_at_s,
                   "from this rig time on publish nothing, heartbeat alive (a frozen rig)")
      ->check(CLI::Range(0.0, 1e5));
  group
      ->add_option("--mock-stall-at-s", mock.stall_at_s,
                   "from this rig time on publish nothing for --mock-stall-ms (a hiccup)")
      ->check(CLI::Range(0.0, 1e5));
  group->add_option("--mock-stall-ms", mock.stall_ms, "the length of that stall")
      ->check(CLI::Range(0.0, 1e7));
  group
      ->add_option("--mock-die-at-s", mock.die_at_s,
                   "at this rig time the process kills itself with SIGKILL (a dead rig)")
      ->check(CLI::Range(0.0, 1e5));
}

}  // namespace hil::common
