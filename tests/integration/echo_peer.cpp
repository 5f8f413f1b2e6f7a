// hil-echo-peer: a second process for the integration tests. Reads PlantState, ActuatorCommand and
// ActuatorOutput on their real topics (per-step QoS, loopback profile by default) and writes every
// sample back unchanged on hil/test/echo/<type>, from the listener thread. Exits 0 after echoing
// --expect samples of each type, 130 on SIGINT/SIGTERM (deleting its participant), 1 after
// --idle-timeout-ms without a sample.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "hil/common/process.hpp"

namespace {

namespace hdds = hil::common::dds;
using hil::common::monotonic_ns;
using hil::common::Shutdown;

struct Counters {
  std::atomic<std::uint64_t> plant{0};
  std::atomic<std::uint64_t> command{0};
  std::atomic<std::uint64_t> output{0};
  std::atomic<std::int64_t> last_ns{0};
};

// Echoes topic `from` onto `to`.
template <class T, class PubSubType>
hdds::Reader<T, PubSubType> echo(hdds::Participant& participant, const std::string& from,
                                 const std::string& to, std::atomic<std::uint64_t>& count,
                                 std::atomic<std::int64_t>& last_ns) {
  auto writer = participant.make_writer<T, PubSubType>(to, hdds::per_step_qos());
  return participant.make_reader<T, PubSubType>(
      from, hdds::per_step_qos(),
      [writer, &count, &last_ns](const T& sample, const hdds::SampleInfo&) mutable {
        writer.write(sample);
        count.fetch_add(1);
        last_ns.store(monotonic_ns());
      });
}

}  // namespace

int main(int argc, char** argv) {
  hil::common::CommonOptions common;
  hdds::TransportExtras extras;
  std::uint64_t expect = 0;
  int idle_timeout_ms = 20000;
  CLI::App app{"hil-echo-peer: echoes PlantState, ActuatorCommand, ActuatorOutput (tests)"};
  hil::common::add_common_options(app, common, hil::common::kDdsOptions | hil::common::kLogOptions);
  hdds::add_transport_extra_options(app, extras);
  app.add_option("--expect", expect,
                 "exit 0 after echoing this many samples of each type (0: run)");
  app.add_option("--idle-timeout-ms", idle_timeout_ms, "exit 1 after this long without a sample")
      ->check(CLI::Range(1, 600000));
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  Shutdown::install();
  auto log = hil::common::make_logger("echo-peer", common.log_level, common.log_file);
  try {
    hdds::Participant participant(hdds::transport_from(common, extras), common.domain_id,
                                  "hil-echo-peer");
    Counters counters;
    counters.last_ns.store(monotonic_ns());
    auto plant = echo<hil::PlantState, hil::PlantStatePubSubType>(participant, "hil/plant/state",
                                                                  "hil/test/echo/plant_state",
                                                                  counters.plant, counters.last_ns);
    auto command = echo<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        participant, "hil/actuator/command", "hil/test/echo/actuator_command", counters.command,
        counters.last_ns);
    auto output = echo<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        participant, "hil/actuator/output", "hil/test/echo/actuator_output", counters.output,
        counters.last_ns);
    log->info("echo peer up: domain {}, participant {}", common.domain_id,
              participant.guid_prefix());
    const std::int64_t idle_ns = static_cast<std::int64_t>(idle_timeout_ms) * 1000000;
    while (!Shutdown::wait_for(std::chrono::milliseconds(20))) {
      if (expect > 0 && counters.plant.load() >= expect && counters.command.load() >= expect &&
          counters.output.load() >= expect) {
        // Let the last echoes be acknowledged (bounded) before the participant goes.
        Shutdown::wait_for(std::chrono::milliseconds(200));
        log->info("echoed {} samples of each type", expect);
        return hil::common::kExitOk;
      }
      if (monotonic_ns() - counters.last_ns.load() > idle_ns) {
        log->error("no sample for {} ms", idle_timeout_ms);
        return hil::common::kExitFailure;
      }
    }
    log->info("stopped by signal {}", Shutdown::signal_number());
    return hil::common::kExitInterrupted;
  } catch (const std::exception& error) {
    log->error("{}", error.what());
    return hil::common::kExitFailure;
  }
}
