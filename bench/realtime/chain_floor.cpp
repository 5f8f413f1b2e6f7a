// hil-bench-chain: the same-run floor of the real-time benchmark (bench/realtime/run.sh). A bare
// chain of three processes doing three hops over Fast DDS at 1 kHz, and nothing else: the head
// ticks at absolute deadlines (as hil-clock's ticker does) and publishes sample k, relay b takes it
// in its listener and publishes k to relay c, which publishes k back to the head. The same
// participant factory, transport profile and per-step QoS as the run's data topics, so its
// overruns are the best any design of a 1 kHz loop over these hops can do on this machine, measured
// minutes apart from the run it is compared with.
//
//   hil-bench-chain --duration-s 60                      # the head spawns and reaps both relays
//   hil-bench-chain --duration-s 60 --rt-priority 50 --spin-us 200
//
// Overrun rule (the clock's, docs/realtime.md): step k is overrun when sample k has not come back
// by the deadline of tick k + 1; step 0 is not judged (its chain opens every writer's first
// delivery). Judged by the arrival stamps, as the clock judges by its acks' arrival stamps. Prints
// one JSON line on stdout: ticks, judged steps, overruns, samples never back, round trip (head's
// publish of k to k's return) and tick jitter, p50 / p99 / max in ns.
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "hil/ClockTick.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "hil/common/process.hpp"
#include "hil/common/self_child.hpp"
#include "hil/common/timing.hpp"
#include "hil/framework/node.hpp"

namespace {

namespace hdds = hil::common::dds;
using hil::common::monotonic_ns;
using hil::common::Shutdown;
using TickWriter = hdds::Writer<hil::ClockTick, hil::ClockTickPubSubType>;
using TickReader = hdds::Reader<hil::ClockTick, hil::ClockTickPubSubType>;

// Topics of the bench only: with a domain of its own, the chain never meets a run's samples.
constexpr const char* kTopicAB = "bench/chain/ab";
constexpr const char* kTopicBC = "bench/chain/bc";
constexpr const char* kTopicCA = "bench/chain/ca";
// Not a step: sent until it has gone round the chain once, so every hop is matched end to end
// before tick 0 (matched on one side does not mean matched on the other).
constexpr std::uint64_t kHandshakeStep = std::numeric_limits<std::uint64_t>::max() - 1;
constexpr std::int64_t kNotBack = std::numeric_limits<std::int64_t>::max();

struct Options {
  hil::common::CommonOptions common;
  hdds::TransportExtras extras;
  std::string role = "head";
  std::string stage = "b";  // relay: b (ab -> bc) or c (bc -> ca)
  double duration_s = 10.0;
  double rate_hz = 1000.0;
  int rt_priority = 0;
  int spin_us = 0;
  int match_timeout_ms = 10000;
  int idle_timeout_ms = 30000;  // relay: exit after this long without a sample
  std::string json;
};

// The run's per-step data topics in real time: reliable, keep-last kRealtimeDataDepth.
hdds::QosPreset chain_qos() {
  return hdds::per_step_qos(hil::common::kRealtimeDataDepth);
}

// ----------------------------------------------------------------------------------------- relay

// What a relay's listener touches: made before its participant, so it outlives every callback.
struct RelayState {
  std::atomic<std::int64_t> last_sample_ns{monotonic_ns()};
  std::atomic<bool> stop{false};
};

int relay_loop(const Options& options, const std::shared_ptr<spdlog::logger>& log,
               hdds::Participant& participant, RelayState& state) {
  const bool b = options.stage == "b";
  log->debug("relay {}: domain {}, {}", options.stage, participant.domain_id(),
             hdds::describe(participant.transport()));
  TickWriter out = participant.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(
      b ? kTopicBC : kTopicCA, chain_qos());
  // Forwarded from on_data_available, in the listener thread, as the run's nodes compute and
  // publish in theirs: no thread hop beyond what DDS itself does.
  participant.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      b ? kTopicAB : kTopicBC, chain_qos(),
      [out, &state](const hil::ClockTick& tick, const hdds::SampleInfo&) mutable {
        out.write(tick);
        state.last_sample_ns.store(monotonic_ns());
        if (tick.kind() == hil::TICK_STOP) state.stop.store(true);
      });
  const std::int64_t idle_ns = static_cast<std::int64_t>(options.idle_timeout_ms) * 1000000;
  while (!Shutdown::requested() && !state.stop.load()) {
    if (monotonic_ns() - state.last_sample_ns.load() > idle_ns) {
      log->warn("relay {}: no sample for {} ms, exiting", options.stage, options.idle_timeout_ms);
      return hil::common::kExitFailure;
    }
    Shutdown::wait_for(std::chrono::milliseconds(50));
  }
  out.wait_for_acknowledgments(std::chrono::milliseconds(500));  // the stop, to the next hop
  return state.stop.load() ? hil::common::kExitOk : hil::common::kExitInterrupted;
}

int run_relay(const Options& options, const std::shared_ptr<spdlog::logger>& log) {
  // A relay must not outlive its head (a head killed by SIGKILL cannot reap it): SIGTERM, the
  // clean way out, when the parent goes; and no relay at all if it is already gone.
  prctl(PR_SET_PDEATHSIG, SIGTERM, 0UL, 0UL, 0UL);
  if (getppid() == 1) {
    log->error("relay {}: the head is gone", options.stage);
    return hil::common::kExitFailure;
  }
  RelayState state;
  hdds::Participant participant(hdds::transport_from(options.common, options.extras),
                                options.common.domain_id, "hil-bench-chain-" + options.stage);
  const int status = relay_loop(options, log, participant, state);
  hil::common::exit_if_teardown_hangs(status);  // bounds the participant's deletion below
  return status;
}

// ------------------------------------------------------------------------------------------ head

std::vector<std::string> relay_arguments(const Options& options, const std::string& stage) {
  std::vector<std::string> args = {"hil-bench-chain",
                                   "--role",
                                   "relay",
                                   "--stage",
                                   stage,
                                   "--domain",
                                   std::to_string(options.common.domain_id),
                                   "--transport",
                                   options.common.transport,
                                   "--log-level",
                                   options.common.log_level,
                                   "--idle-timeout-ms",
                                   std::to_string(options.idle_timeout_ms)};
  if (!options.common.interface_address.empty()) {
    args.insert(args.end(), {"--interface", options.common.interface_address});
  }
  args.insert(args.end(), {"--discovery-server", options.common.discovery_server});
  for (const auto& peer : options.extras.peers) {
    args.insert(args.end(), {"--peer", peer});
  }
  if (options.extras.shm) args.emplace_back("--shm");
  if (options.extras.no_shm) args.emplace_back("--no-shm");
  return args;
}

// The clock's ticker settings (participants/clock/clock_main.cpp, run_ticker), on the
// calling thread: 1 ns timer slack, and with --rt-priority SCHED_FIFO and mlockall. A refusal is
// reported, not fatal, as the clock does.
void configure_ticker_thread(const Options& options, const std::shared_ptr<spdlog::logger>& log) {
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (options.rt_priority <= 0) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    log->warn("--rt-priority: mlockall refused ({})", std::strerror(errno));
  }
  sched_param param{};
  param.sched_priority = options.rt_priority;
  if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); error != 0) {
    log->warn("--rt-priority {}: SCHED_FIFO refused ({}); the ticker runs at normal priority",
              options.rt_priority, std::strerror(error));
  }
}

// As hil-clock's sleep_until_ns: sleep to the deadline, or to spin_us before it and spin the rest.
void sleep_until_ns(std::int64_t deadline_ns, int spin_us) {
  const std::int64_t wake_ns = deadline_ns - static_cast<std::int64_t>(spin_us) * 1000;
  timespec ts{static_cast<time_t>(wake_ns / 1'000'000'000),
              static_cast<long>(wake_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  while (spin_us > 0 && monotonic_ns() < deadline_ns) {
  }
}

nlohmann::json to_json(const hil::common::TimingStats& stats) {
  return {
      {"count", stats.count}, {"p50", stats.p50_ns}, {"p99", stats.p99_ns}, {"max", stats.max_ns}};
}

// What the head's listener touches: made before its participant, so it outlives every callback.
// One arrival slot per step, filled by the listener and read once the ticker is done: no lock in
// the loop.
struct HeadState {
  explicit HeadState(std::size_t ticks) : back_ns(ticks) {
    for (auto& slot : back_ns) slot.store(kNotBack, std::memory_order_relaxed);
  }
  std::vector<std::atomic<std::int64_t>> back_ns;
  std::atomic<bool> handshake_back{false};
  std::atomic<std::uint64_t> unexpected{0};
};

int head_loop(const Options& options, const std::shared_ptr<spdlog::logger>& log,
              hdds::Participant& participant, HeadState& state) {
  const auto dt_ns = static_cast<std::int64_t>(1e9 / options.rate_hz);
  const std::size_t ticks = state.back_ns.size();
  std::vector<std::int64_t> sent_ns(ticks, 0);
  log->debug("head: domain {}, {}", participant.domain_id(),
             hdds::describe(participant.transport()));
  TickWriter out =
      participant.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(kTopicAB, chain_qos());
  // Stamped in the listener on arrival, as the clock stamps its acks.
  TickReader in = participant.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      kTopicCA, chain_qos(), [&state, ticks](const hil::ClockTick& tick, const hdds::SampleInfo&) {
        const std::int64_t now = monotonic_ns();
        const std::uint64_t step = tick.stamp().step();
        if (tick.kind() != hil::TICK_STEP) return;
        if (step == kHandshakeStep) {
          state.handshake_back.store(true);
        } else if (step < ticks) {
          state.back_ns[step].store(now, std::memory_order_release);
        } else {
          state.unexpected.fetch_add(1);
        }
      });

  // Stopped and reaped on every way out (1 s for a clean exit first).
  hil::common::SelfChild relay_b(relay_arguments(options, "b"), std::chrono::milliseconds(1000));
  hil::common::SelfChild relay_c(relay_arguments(options, "c"), std::chrono::milliseconds(1000));
  if (!relay_b.started() || !relay_c.started()) {
    log->error("could not start the relay processes");
    return hil::common::kExitFailure;
  }
  const std::chrono::milliseconds match_timeout(options.match_timeout_ms);
  if (!out.wait_for_matched(1, match_timeout) || !in.wait_for_matched(1, match_timeout)) {
    log->error("head: the relays did not match within {} ms ({} readers of {}, {} writers of {})",
               options.match_timeout_ms, out.matched_count(), kTopicAB, in.matched_count(),
               kTopicCA);
    return hil::common::kExitFailure;
  }
  {
    hil::ClockTick hello;
    hello.kind(hil::TICK_STEP);
    hello.stamp().step(kHandshakeStep);
    const std::int64_t give_up = monotonic_ns() + std::int64_t{options.match_timeout_ms} * 1000000;
    while (!state.handshake_back.load() && !Shutdown::requested() && monotonic_ns() < give_up) {
      out.write(hello);
      Shutdown::wait_for(std::chrono::milliseconds(20));
    }
    if (!state.handshake_back.load()) {
      log->error("head: no sample came round the chain within {} ms", options.match_timeout_ms);
      return hil::common::kExitFailure;
    }
  }

  hil::common::DurationHistogram jitter;
  std::int64_t t0 = 0;
  // A thread of its own, as hil-clock's ticker: SCHED_FIFO stays on it, never on the DDS threads.
  std::thread ticker([&] {
    configure_ticker_thread(options, log);
    t0 = monotonic_ns() + 1'000'000;  // 1 ms for the first deadline to be in time (the clock's)
    hil::ClockTick tick;
    tick.kind(hil::TICK_STEP);
    tick.dt_ns(dt_ns);
    for (std::size_t k = 0; k < ticks && !Shutdown::requested(); ++k) {
      const std::int64_t due = t0 + static_cast<std::int64_t>(k) * dt_ns;
      sleep_until_ns(due, options.spin_us);
      const std::int64_t now = monotonic_ns();
      jitter.add(now - due);
      sent_ns[k] = now;
      tick.stamp().step(k);
      tick.stamp().t_ns(static_cast<std::int64_t>(k) * dt_ns);
      tick.wall_time_ns(now);
      out.write(tick);
    }
    // The last step is judged at the deadline after it, as the clock's last check.
    if (!Shutdown::requested()) {
      sleep_until_ns(t0 + static_cast<std::int64_t>(ticks) * dt_ns, options.spin_us);
    }
  });
  ticker.join();
  // Samples still on their way (overruns already: this only completes the round-trip statistics).
  const std::int64_t straggle_until = monotonic_ns() + 200'000'000;
  while (!Shutdown::requested() && monotonic_ns() < straggle_until && ticks > 0 &&
         state.back_ns[ticks - 1].load() == kNotBack) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  {
    hil::ClockTick stop;
    stop.kind(hil::TICK_STOP);
    out.write(stop);
    out.wait_for_acknowledgments(std::chrono::milliseconds(500));
  }
  const int status_b = relay_b.stop(std::chrono::milliseconds(2000));
  const int status_c = relay_c.stop(std::chrono::milliseconds(2000));
  if (Shutdown::requested()) return hil::common::kExitInterrupted;

  hil::common::DurationHistogram round_trip;
  std::uint64_t overruns = 0;
  std::uint64_t never_back = 0;
  for (std::size_t k = 0; k < ticks; ++k) {
    const std::int64_t back = state.back_ns[k].load(std::memory_order_acquire);
    if (back == kNotBack) {
      ++never_back;
    } else {
      round_trip.add(back - sent_ns[k]);
    }
    if (k == 0) continue;  // step 0 is not judged (the clock's rule)
    if (back > t0 + static_cast<std::int64_t>(k + 1) * dt_ns) ++overruns;
  }
  const nlohmann::json result = {{"tool", "hil-bench-chain"},
                                 {"rate_hz", options.rate_hz},
                                 {"duration_s", options.duration_s},
                                 {"ticks", ticks},
                                 {"judged", ticks > 0 ? ticks - 1 : 0},
                                 {"overruns", overruns},
                                 {"never_back", never_back},
                                 {"unexpected", state.unexpected.load()},
                                 {"round_trip_ns", to_json(round_trip.stats())},
                                 {"tick_jitter_ns", to_json(jitter.stats())},
                                 {"transport", hdds::describe(participant.transport())},
                                 {"domain", participant.domain_id()},
                                 {"rt_priority", options.rt_priority},
                                 {"spin_us", options.spin_us},
                                 {"relay_exit", {status_b, status_c}}};
  std::printf("%s\n", result.dump().c_str());
  std::fflush(stdout);
  if (!options.json.empty()) {
    std::ofstream file(options.json);
    file << result.dump(2) << "\n";
    if (!file) {
      log->error("cannot write {}", options.json);
      return hil::common::kExitFailure;
    }
  }
  if (status_b != hil::common::kExitOk || status_c != hil::common::kExitOk) {
    log->warn("relay exit status: b {}, c {}", status_b, status_c);
  }
  return hil::common::kExitOk;
}

int run_head(const Options& options, const std::shared_ptr<spdlog::logger>& log) {
  HeadState state(static_cast<std::size_t>(options.duration_s * options.rate_hz));
  hdds::Participant participant(hdds::transport_from(options.common, options.extras),
                                options.common.domain_id, "hil-bench-chain-head");
  const int status = head_loop(options, log, participant, state);
  hil::common::exit_if_teardown_hangs(status);  // bounds the participant's deletion below
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"hil-bench-chain: overruns of a bare 3-process, 3-hop DDS chain at 1 kHz (floor)"};
  hil::common::add_common_options(app, options.common,
                                  hil::common::kDdsOptions | hil::common::kLogOptions);
  hdds::add_transport_extra_options(app, options.extras);
  hil::common::add_checked_option(app, "--role", options.role,
                                  "head (spawns and reaps both relays) or relay",
                                  CLI::IsMember({"head", "relay"}));
  hil::common::add_checked_option(app, "--stage", options.stage,
                                  "relay: b (ab -> bc) or c (bc -> ca)", CLI::IsMember({"b", "c"}));
  hil::common::add_checked_option(app, "--duration-s", options.duration_s,
                                  "how long the head ticks", CLI::Range(0.01, 3600.0));
  hil::common::add_checked_option(app, "--rate-hz", options.rate_hz, "tick rate",
                                  CLI::Range(1.0, 10000.0));
  app.add_option("--rt-priority", options.rt_priority, "head's ticker: SCHED_FIFO priority")
      ->check(CLI::Range(0, 99));
  app.add_option("--spin-us", options.spin_us,
                 "head's ticker: sleep until this long before the deadline, then spin")
      ->check(CLI::Range(0, 100000));
  hil::common::add_checked_option(app, "--match-timeout-ms", options.match_timeout_ms,
                                  "wait for the chain to match", CLI::Range(1, 600000));
  hil::common::add_checked_option(app, "--idle-timeout-ms", options.idle_timeout_ms,
                                  "relay: exit after this long without a sample",
                                  CLI::Range(1, 3600000));
  app.add_option("--json", options.json, "head: also write the results to this JSON file");
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  Shutdown::install();
  // Logs go to stderr: stdout carries the one JSON line run.sh parses.
  auto log =
      hil::common::make_logger("bench-chain", options.common.log_level, options.common.log_file);
  // The head without an explicit --domain leases a run domain of its own, so it meets no run.
  if (options.role == "head" && app.count("--domain") == 0) {
    options.common.domain_id = hdds::domain_id_for_this_process();
  }
  // UDP only: end without announcing the participant's removal, as every process of a run does
  // (hil::common::exit_skipping_teardown says why); with --shm it is deleted (its /dev/shm files).
  hdds::retire_participants_on_destroy();
  int status = hil::common::kExitFailure;
  try {
    status = options.role == "head" ? run_head(options, log) : run_relay(options, log);
  } catch (const std::exception& error) {
    log->error("{}", error.what());
    status = hil::common::kExitFailure;
  }
  if (hdds::participants_retired()) hil::common::exit_skipping_teardown(status);
  return status;
}
