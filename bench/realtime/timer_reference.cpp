// hil-bench-timer: the reference of the real-time benchmark (bench/realtime/run.sh). A bare thread
// that wakes at t0 + k dt (clock_nanosleep, absolute, CLOCK_MONOTONIC, 1 ns timer slack) and does
// nothing else: its lateness is this machine's floor for hil-clock's tick jitter, measured in the
// same run. Same options as the ticker: --rt-priority (SCHED_FIFO) and --spin-us.
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <CLI/CLI.hpp>

#include "hil/common/process.hpp"
#include "hil/common/timing.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hil-bench-timer: wake-up lateness of a bare periodic thread (the reference)"};
  double dt_s = 0.001;
  double duration_s = 10.0;
  int rt_priority = 0;
  int spin_us = 0;
  app.add_option("--dt-s", dt_s, "period")->check(CLI::Range(1e-5, 1.0))->capture_default_str();
  app.add_option("--duration-s", duration_s, "how long")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority (0 = normal)")
      ->check(CLI::Range(0, 99));
  app.add_option("--spin-us", spin_us, "sleep until this long before the deadline, then spin")
      ->check(CLI::Range(0, 100000));
  CLI11_PARSE(app, argc, argv);
  if (rt_priority > 0) {
    sched_param param{};
    param.sched_priority = rt_priority;
    if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); error != 0) {
      std::fprintf(stderr, "hil-bench-timer: SCHED_FIFO refused: %s\n", std::strerror(error));
      return 1;
    }
  }
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const auto dt_ns = static_cast<std::int64_t>(dt_s * 1e9);
  const auto periods = static_cast<std::int64_t>(duration_s / dt_s);
  hil::common::DurationHistogram lateness;
  const std::int64_t t0 = hil::common::monotonic_ns() + dt_ns;
  for (std::int64_t k = 0; k < periods; ++k) {
    const std::int64_t deadline = t0 + k * dt_ns;
    const std::int64_t wake = deadline - static_cast<std::int64_t>(spin_us) * 1000;
    timespec ts{static_cast<time_t>(wake / 1'000'000'000), static_cast<long>(wake % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    while (spin_us > 0 && hil::common::monotonic_ns() < deadline) {
    }
    lateness.add(hil::common::monotonic_ns() - deadline);
  }
  const auto s = lateness.stats();
  std::printf("{\"count\": %llu, \"p50\": %lld, \"p99\": %lld, \"max\": %lld}\n",
              static_cast<unsigned long long>(s.count), static_cast<long long>(s.p50_ns),
              static_cast<long long>(s.p99_ns), static_cast<long long>(s.max_ns));
  return 0;
}
