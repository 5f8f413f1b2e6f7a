// hil-plant-cyclone: the aircraft plant (plant core, eq. 1) as a lockstep participant on Cyclone
// DDS (C API), interoperating with the Fast DDS clock, actuator, controller and recorder. The step
// protocol is hil_protocol's, as hil-plant's; the topics, QoS and results are hil-plant's
// (docs/cyclone-plant.md, docs/lockstep.md).
#include <cstdlib>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "hil/cyclone/bind_guard.hpp"
#include "hil/cyclone/plant_participant.hpp"
#include "hil/cyclone/support.hpp"

int main(int argc, char** argv) {
  namespace hc = hil::cyclone;
  CLI::App app{"hil-plant-cyclone: the aircraft plant as a lockstep participant on Cyclone DDS"};
  hc::PlantOptions options;
  std::string transport = "loopback";
  std::string interface_address;
  std::string log_level = "info";
  std::string log_file;
  bool no_shm = false;
  app.add_option("--domain", options.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--transport", transport,
                 "loopback (127.0.0.1 only) or lan (--interface, --peer); UDPv4, no multicast")
      ->check(CLI::IsMember({"loopback", "lan"}))
      ->capture_default_str();
  app.add_option("--interface", interface_address, "lan: IPv4 address of the interface to use");
  app.add_option("--peer", options.network.peers,
                 "lan: unicast discovery peer a.b.c.d[:port] (repeatable)");
  app.add_flag("--no-shm", no_shm,
               "accepted for compatibility with hil-plant: this plant always uses UDP only");
  bool shm = false;
  app.add_flag("--shm", shm,
               "accepted for compatibility with hil-plant: this plant always uses UDP only");
  app.add_option("--scenario", options.scenario,
                 "scenario file: refuse a run whose scenario differs (exit 2)")
      ->check(CLI::ExistingFile);
  app.add_option("--config-timeout-s", options.config_timeout_s,
                 "how long to wait for the run configuration")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|critical|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--log-file", log_file, "also write the log here");
  app.add_option("--cyclone-trace", options.network.trace_file,
                 "write Cyclone DDS's own trace to this file (debugging interop)");
  app.add_option(
         "--cyclone-trace-categories", options.network.trace_categories,
         "Cyclone trace: categories (e.g. config,discovery) or a verbosity (finest, fine, config)")
      ->default_str("config,discovery");
  std::string security;
  app.add_option("--security", security,
                 "refused: this plant cannot join a secure run (docs/cyclone-plant.md)");
  try {
    app.parse(argc, argv);
    if (!security.empty()) {
      // Debian's Cyclone DDS 0.10.2 packages ship no DDS Security plugin libraries
      // (libdds_security_auth and the rest): a secure run's participants would not authenticate
      // it, and it would take part unprotected. Refused rather than half-joined.
      throw CLI::ValidationError(
          "--security",
          "Debian's Cyclone DDS 0.10.2 ships no DDS Security plugins: "
          "hil-plant-cyclone cannot join a secure run (use hil-plant, or a run "
          "without --security)");
    }
    if (transport == "lan") {
      if (interface_address.empty()) {
        throw CLI::ValidationError("--interface",
                                   "transport lan: --interface is required (IPv4 address)");
      }
      options.network.interface_address = interface_address;
    } else if (!interface_address.empty() && interface_address != "127.0.0.1") {
      throw CLI::ValidationError("--interface", "transport loopback uses 127.0.0.1 only");
    } else if (!options.network.peers.empty()) {
      throw CLI::ValidationError("--peer", "transport loopback has no peers but 127.0.0.1");
    }
    hc::check(options.network);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? hc::kExitOk : hc::kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "hil-plant-cyclone: " << e.what() << "\n";
    return hc::kExitUsage;
  }

  auto log = hc::make_logger("plant", log_level, log_file);
  hc::install_signal_handlers();
  // Cyclone 0.10 binds its receive sockets to 0.0.0.0; bind them to the interface instead.
  hc::install_bind_guard(options.network.interface_address);
  const int status = hc::run_plant(options, log);  // teardown bounded to 5 s inside
  log->info("exit {}", status);
  return status;
}
