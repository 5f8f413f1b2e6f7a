// hil-latency: ping-pong latency probe between two processes over the project's per-step topic QoS
// (topics hil/probe/ping and hil/probe/pong, type hil::LatencyProbe). See docs/latency.md.
//
//   hil-latency --role both --samples 10000            # spawns its own pong process
//   hil-latency --role pong --domain 7 &  hil-latency --role ping --domain 7
//
// Every wait is bounded: a pong that does not come back within --timeout-ms is counted as lost.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "hil/LatencyProbePubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "hil/common/process.hpp"
#include "hil/common/self_child.hpp"
#include "stats.hpp"

namespace {

namespace hdds = hil::common::dds;
using hil::common::monotonic_ns;
using hil::common::Shutdown;
using ProbeWriter = hdds::Writer<hil::LatencyProbe, hil::LatencyProbePubSubType>;
using ProbeReader = hdds::Reader<hil::LatencyProbe, hil::LatencyProbePubSubType>;

constexpr const char* kPingTopic = "hil/probe/ping";
constexpr const char* kPongTopic = "hil/probe/pong";
constexpr std::uint64_t kStopStep = std::numeric_limits<std::uint64_t>::max();
constexpr std::uint64_t kHandshakeStep = kStopStep - 1;

struct Options {
  hil::common::CommonOptions common;
  hdds::TransportExtras extras;
  std::string role = "both";
  std::string mode = "listener";
  std::size_t samples = 10000;
  std::size_t warmup = 1000;
  int timeout_ms = 1000;  // per pong
  int match_timeout_ms = 10000;
  int idle_timeout_ms = 30000;  // pong: exit after this long without a ping
  std::string json;
  bool no_data_sharing = false;
};

hdds::TransportOptions transport_of(const Options& options) {
  hdds::TransportOptions transport = hdds::transport_from(options.common, options.extras);
  transport.data_sharing = !options.no_data_sharing;
  return transport;
}

hdds::WakeMode wake_mode(const Options& options) {
  return options.mode == "waitset" ? hdds::WakeMode::kWaitSet : hdds::WakeMode::kListener;
}

// ------------------------------------------------------------------------------------------ pong

int run_pong(const Options& options, const std::shared_ptr<spdlog::logger>& log) {
  hdds::Participant participant(transport_of(options), options.common.domain_id,
                                "hil-latency-pong");
  log->info("pong: domain {}, {}, wake {}", participant.domain_id(),
            hdds::describe(participant.transport()), options.mode);
  ProbeWriter pong = participant.make_writer<hil::LatencyProbe, hil::LatencyProbePubSubType>(
      kPongTopic, hdds::per_step_qos());
  std::atomic<std::int64_t> last_ping_ns{monotonic_ns()};
  std::atomic<bool> stop{false};
  auto answer = [&pong, &last_ping_ns, &stop](const hil::LatencyProbe& ping) {
    last_ping_ns.store(monotonic_ns());
    if (ping.stamp().step() == kStopStep) {
      stop.store(true);
      return;
    }
    pong.write(ping);
  };
  ProbeReader reader;
  if (wake_mode(options) == hdds::WakeMode::kListener) {
    // The reply is written from on_data_available, in the listener thread: no thread hop.
    reader = participant.make_reader<hil::LatencyProbe, hil::LatencyProbePubSubType>(
        kPingTopic, hdds::per_step_qos(),
        [&answer](const hil::LatencyProbe& ping, const hdds::SampleInfo&) { answer(ping); });
  } else {
    reader = participant.make_reader<hil::LatencyProbe, hil::LatencyProbePubSubType>(
        kPingTopic, hdds::per_step_qos(), {}, hdds::WakeMode::kWaitSet);
  }
  const std::int64_t idle_ns = static_cast<std::int64_t>(options.idle_timeout_ms) * 1000000;
  hil::LatencyProbe ping;
  while (!Shutdown::requested() && !stop.load()) {
    if (monotonic_ns() - last_ping_ns.load() > idle_ns) {
      log->warn("pong: no ping for {} ms, exiting", options.idle_timeout_ms);
      return hil::common::kExitFailure;
    }
    if (wake_mode(options) == hdds::WakeMode::kListener) {
      Shutdown::wait_for(std::chrono::milliseconds(50));
      continue;
    }
    if (reader.wait_for_data(std::chrono::milliseconds(100))) {
      while (reader.take_next(ping)) {
        answer(ping);
      }
    }
  }
  log->info("pong: done");
  return Shutdown::requested() && !stop.load() ? hil::common::kExitInterrupted
                                               : hil::common::kExitOk;
}

// ------------------------------------------------------------------------------------------ ping

nlohmann::json to_json(const hil::tools::LatencySummary& summary) {
  return {{"count", summary.count}, {"min", summary.min}, {"median", summary.median},
          {"p90", summary.p90},     {"p99", summary.p99}, {"max", summary.max},
          {"mean", summary.mean}};
}

void print(const char* label, const hil::tools::LatencySummary& s) {
  std::printf("%-22s min %8.1f  median %8.1f  p90 %8.1f  p99 %8.1f  max %9.1f  mean %8.1f\n", label,
              s.min, s.median, s.p90, s.p99, s.max, s.mean);
}

// Matched on this side does not mean the pong's writer has matched our reader yet: ping until one
// pong comes back (bounded), so the first measured ping does not wait out a lost reply. False if
// none came back.
bool handshake(ProbeWriter& ping, ProbeReader& pong, std::chrono::milliseconds timeout) {
  hil::LatencyProbe hello;
  hello.stamp().step(kHandshakeStep);
  hil::LatencyProbe answer;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool answered = false;
  while (!answered && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    ping.write(hello);
    while (pong.take_next_within(answer, std::chrono::milliseconds(50))) {
      if (answer.stamp().step() == kHandshakeStep) {
        answered = true;
        break;
      }
    }
  }
  if (!answered) return false;
  while (pong.take_next(answer)) {
  }
  return true;
}

// What the measured ping-pongs gave.
struct PingResults {
  std::vector<double> round_trip_us;  // of the answered pings after the warmup
  std::size_t lost = 0;               // measured pings whose pong did not come back in time
  std::size_t stale = 0;              // late pongs of earlier pings
  double wall_s = 0;
};

// The warmup and measured ping-pongs, one at a time, each waiting at most --timeout-ms; then the
// pong is told to finish (bounded: it also exits on its idle timeout or SIGTERM).
PingResults measure(const Options& options, ProbeWriter& ping, ProbeReader& pong,
                    const std::shared_ptr<spdlog::logger>& log) {
  PingResults results;
  results.round_trip_us.reserve(options.samples);
  const std::chrono::milliseconds pong_timeout(options.timeout_ms);
  hil::LatencyProbe sample;
  for (std::size_t i = 0; i < 6; ++i) sample.payload()[i] = 0.5 * static_cast<double>(i);
  hil::LatencyProbe reply;
  const std::size_t total = options.warmup + options.samples;
  const std::int64_t started_ns = monotonic_ns();
  for (std::size_t i = 0; i < total && !Shutdown::requested(); ++i) {
    sample.stamp().step(i);
    const std::int64_t send_ns = monotonic_ns();
    sample.send_ns(send_ns);
    if (!ping.write(sample)) {
      log->warn("ping: write {} failed", i);
    }
    const auto deadline = std::chrono::steady_clock::now() + pong_timeout;
    bool answered = false;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (!pong.take_next_within(reply, std::max(left, std::chrono::milliseconds(0)))) {
        break;
      }
      if (reply.stamp().step() == i && reply.send_ns() == send_ns) {
        const std::int64_t now = monotonic_ns();
        if (i >= options.warmup) {
          results.round_trip_us.push_back(static_cast<double>(now - send_ns) / 1000.0);
        }
        answered = true;
        break;
      }
      ++results.stale;  // a late pong of an earlier ping
    }
    if (!answered && i >= options.warmup) {
      ++results.lost;
    }
    if (!answered) {
      log->warn("ping: pong {} not back within {} ms", i, options.timeout_ms);
    }
  }
  results.wall_s = static_cast<double>(monotonic_ns() - started_ns) / 1e9;
  sample.stamp().step(kStopStep);
  ping.write(sample);
  ping.wait_for_acknowledgments(std::chrono::milliseconds(500));
  return results;
}

// The summary on stdout and, with --json, the results file. False if that file cannot be written.
bool report(const Options& options, const hdds::Participant& participant,
            const PingResults& results, const std::shared_ptr<spdlog::logger>& log) {
  std::vector<double> one_way_us(results.round_trip_us);
  for (double& value : one_way_us) value /= 2.0;
  const auto one_way = hil::tools::summarize(one_way_us);
  const auto round_trip = hil::tools::summarize(results.round_trip_us);
  const bool shm = participant.transport().profile == hdds::kLoopbackProfile &&
                   participant.transport().shared_memory;
  std::printf(
      "hil-latency: %zu samples (+%zu warmup), lost %zu, stale %zu, %.2f s; %s, data-sharing %s, "
      "wake %s\n",
      round_trip.count, options.warmup, results.lost, results.stale, results.wall_s,
      hdds::describe(participant.transport()).c_str(),
      participant.data_sharing_allowed() ? "auto" : "off", options.mode.c_str());
  print("one-way latency [us]", one_way);
  print("round trip [us]", round_trip);
  std::fflush(stdout);

  if (options.json.empty()) return true;
  nlohmann::json out = {{"tool", "hil-latency"},
                        {"samples", options.samples},
                        {"warmup", options.warmup},
                        {"received", round_trip.count},
                        {"lost", results.lost},
                        {"stale", results.stale},
                        {"wall_time_s", results.wall_s},
                        {"domain", participant.domain_id()},
                        {"transport", participant.transport().profile},
                        {"shared_memory", shm},
                        {"data_sharing", participant.data_sharing_allowed()},
                        {"wake", options.mode},
                        {"qos", "per-step (reliable, volatile, keep-last 8, synchronous)"},
                        {"one_way_us", to_json(one_way)},
                        {"round_trip_us", to_json(round_trip)}};
  std::ofstream file(options.json);
  file << out.dump(2) << "\n";
  if (!file) {
    log->error("cannot write {}", options.json);
    return false;
  }
  return true;
}

int run_ping(const Options& options, const std::shared_ptr<spdlog::logger>& log) {
  hdds::Participant participant(transport_of(options), options.common.domain_id,
                                "hil-latency-ping");
  log->info("ping: domain {}, {}, wake {}", participant.domain_id(),
            hdds::describe(participant.transport()), options.mode);
  ProbeWriter ping = participant.make_writer<hil::LatencyProbe, hil::LatencyProbePubSubType>(
      kPingTopic, hdds::per_step_qos());
  ProbeReader pong = participant.make_reader<hil::LatencyProbe, hil::LatencyProbePubSubType>(
      kPongTopic, hdds::per_step_qos(), {}, wake_mode(options));
  const std::chrono::milliseconds match_timeout(options.match_timeout_ms);
  if (!ping.wait_for_matched(1, match_timeout) || !pong.wait_for_matched(1, match_timeout)) {
    log->error("ping: no pong process matched within {} ms (ping readers {}, pong writers {})",
               options.match_timeout_ms, ping.matched_count(), pong.matched_count());
    return hil::common::kExitFailure;
  }
  if (!handshake(ping, pong, match_timeout)) {
    log->error("ping: the pong process never answered within {} ms", options.match_timeout_ms);
    return hil::common::kExitFailure;
  }
  const PingResults results = measure(options, ping, pong, log);
  if (!report(options, participant, results, log)) return hil::common::kExitFailure;
  if (Shutdown::requested()) return hil::common::kExitInterrupted;
  // summarize() counts every value it is given.
  return !results.round_trip_us.empty() ? hil::common::kExitOk : hil::common::kExitFailure;
}

std::vector<std::string> pong_arguments(const Options& options) {
  std::vector<std::string> args = {"hil-latency",
                                   "--role",
                                   "pong",
                                   "--domain",
                                   std::to_string(options.common.domain_id),
                                   "--transport",
                                   options.common.transport,
                                   "--mode",
                                   options.mode,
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
  if (options.extras.shm) {
    args.emplace_back("--shm");
  }
  if (options.extras.no_shm) {
    args.emplace_back("--no-shm");
  }
  if (options.no_data_sharing) {
    args.emplace_back("--no-data-sharing");
  }
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"hil-latency: DDS ping-pong latency probe on the per-step topic QoS"};
  hil::common::add_common_options(app, options.common,
                                  hil::common::kDdsOptions | hil::common::kLogOptions);
  hdds::add_transport_extra_options(app, options.extras);
  hil::common::add_checked_option(app, "--role", options.role,
                                  "ping, pong, or both (spawns its own pong process)",
                                  CLI::IsMember({"ping", "pong", "both"}));
  hil::common::add_checked_option(
      app, "--mode", options.mode,
      "listener: pong replies in on_data_available, ping woken by a condition variable "
      "fed by the listener; waitset: both sides wait on a WaitSet",
      CLI::IsMember({"listener", "waitset"}));
  hil::common::add_checked_option(app, "--samples", options.samples, "measured ping-pongs",
                                  CLI::PositiveNumber);
  app.add_option("--warmup", options.warmup, "ping-pongs before measuring")->capture_default_str();
  hil::common::add_checked_option(app, "--timeout-ms", options.timeout_ms,
                                  "wait for each pong, then count it lost", CLI::Range(1, 60000));
  hil::common::add_checked_option(app, "--match-timeout-ms", options.match_timeout_ms,
                                  "wait for the peer to match", CLI::Range(1, 600000));
  hil::common::add_checked_option(app, "--idle-timeout-ms", options.idle_timeout_ms,
                                  "pong: exit after this long without a ping",
                                  CLI::Range(1, 3600000));
  app.add_flag("--no-data-sharing", options.no_data_sharing,
               "loopback with shared memory: samples over the SHM transport, not data-sharing");
  app.add_option("--json", options.json, "also write the results to this JSON file");
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  Shutdown::install();
  auto log = hil::common::make_logger("latency", options.common.log_level, options.common.log_file);
  // `both` without an explicit --domain gets a domain of its own, so concurrent runs do not meet.
  if (options.role == "both" && app.count("--domain") == 0) {
    options.common.domain_id = hdds::domain_id_for_this_process();
  }
  try {
    if (options.role == "pong") {
      return run_pong(options, log);
    }
    if (options.role == "ping") {
      return run_ping(options, log);
    }
    hil::common::SelfChild pong_process(
        pong_arguments(options));  // killed and reaped on every way out
    if (!pong_process.started()) {
      log->error("could not start the pong process");
      return hil::common::kExitFailure;
    }
    const int status = run_ping(options, log);
    const int pong_status = pong_process.stop(std::chrono::milliseconds(3000));
    if (pong_status != hil::common::kExitOk) {
      log->warn("pong process exited with status {}", pong_status);
    }
    return status;
  } catch (const std::exception& error) {
    log->error("{}", error.what());
    return hil::common::kExitFailure;
  }
}
