// The faults of a free-running participant standing in for a rig (hil-plant --mock-*, tests,
// docs/rig-integration.md): what a real rig does to a loop, so that every watchdog has a test
// without hardware. Times are the rig's own (n dt). The participant host applies them to any
// free-running participant; a participant's own code knows nothing of them.
#pragma once

#include <cstdint>
#include <random>

#include <spdlog/logger.h>
#include <CLI/CLI.hpp>

namespace hil::common {

class MockRig {
 public:
  std::int64_t latency_ns = 0;     // each sample leaves this long after its period began ...
  std::int64_t jitter_ns = 0;      // ... plus a uniform 0..jitter (seeded: the same every run)
  std::uint64_t drop_every = 0;    // every Nth period publishes nothing (0: none)
  std::int64_t freeze_at_ns = -1;  // from this rig time on nothing is published (heartbeat alive)
  std::int64_t stall_at_ns = -1;   // from this rig time nothing is published for stall_ns
  std::int64_t stall_ns = 0;       // (a hiccup: then the rig goes on)
  std::int64_t die_at_ns = -1;     // at this rig time the process kills itself (SIGKILL)

  // At the start of period n: SIGKILL if the rig's time to die has come (no status, no goodbye).
  void die_if_due(std::uint64_t n, std::int64_t dt_ns, spdlog::logger& log) const;
  // Whether period n publishes (frozen, stalled and dropped periods do not); logs the first
  // period of a freeze and of a stall.
  bool publishes(std::uint64_t n, std::int64_t dt_ns, spdlog::logger& log);
  // Holds the sample back until latency + U(0, jitter) after the period began (monotonic ns).
  void delay(std::int64_t period_start_ns);

 private:
  bool frozen_ = false;
  bool stalled_ = false;
  std::mt19937_64 random_{1};
};

// The command-line form of the faults (--mock-latency-us, ...).
struct MockRigOptions {
  double latency_us = 0, jitter_us = 0, freeze_at_s = -1, die_at_s = -1, stall_at_s = -1,
         stall_ms = 0;
  std::uint64_t drop_every = 0;
  bool any() const {
    return latency_us > 0 || jitter_us > 0 || freeze_at_s >= 0 || die_at_s >= 0 || drop_every > 0 ||
           stall_at_s >= 0;
  }
  MockRig rig() const;
};
// Registers the "mock rig" option group.
void add_mock_rig_options(CLI::App& app, MockRigOptions& options);

}  // namespace hil::common
