#include "hil/launcher/run_plan.hpp"

#include <cstdio>
#include <filesystem>

#include "hil/common/process.hpp"

namespace hil::launcher {
namespace fs = std::filesystem;

// The flags are registered in the order `hil-run --help` lists them.
CLI::Option* add_run_options(CLI::App& app, RunOptions& opt, const std::string& default_scenario) {
  app.add_option("scenario", opt.scenario_path,
                 "scenario file (TOML); default " + default_scenario);
  app.add_option("--out,-o", opt.out_dir, "run folder to write (default: runs/<name>)");
  app.add_option("--external", opt.external,
                 "do not start this participant: it is run by hand, here or on another machine "
                 "(repeatable)")
      ->check(CLI::IsMember({"plant", "actuator", "controller"}));
  app.add_option("--expect", opt.expect,
                 "an extra participant in the barrier that you start yourself, e.g. hil-monitor "
                 "record --barrier (participant 'monitor'); the clock waits for it to be READY "
                 "and for its acknowledgement of every step (repeatable)")
      ->check(CLI::Validator(
          [](std::string& name) -> std::string {
            if (name == common::names::kClock || name == common::names::kPlant ||
                name == common::names::kActuator || name == common::names::kController ||
                name == common::names::kRecorder) {
              return "'" + name + "' is a participant of the run already (use --external)";
            }
            return common::names::check(name);
          },
          "NAME"));
  app.add_option("--set", opt.overrides,
                 "override a scenario key: KEY=VALUE (repeatable), e.g. run.duration_s=100");
  auto* rtf_option =
      app.add_option("--rtf", opt.rtf,
                     "real-time factor of the lockstep clock (0 = as fast as possible)")
          ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--window", opt.window,
                 "lockstep grant window passed to hil-clock: steps granted ahead of the last "
                 "completed one (1 = one tick per step; default: the clock's, 4; docs/lockstep.md)")
      ->check(CLI::Range(1, 6));
  common::add_realtime_options(app, opt.realtime);
  app.add_option("--domain", opt.domain, "DDS domain id (default: a free one picked for this run)")
      ->check(CLI::Range(0, 232));
  app.add_flag("--no-figures", opt.no_figures, "skip the gnuplot figures");
  app.add_flag("--quiet,-q", opt.quiet, "only warnings, errors and the summary");
  app.add_flag("--progress", opt.progress, "show progress even if stderr is not a terminal");
  common::add_checked_option(
      app, "--log-level", opt.log_level, "log level of every process",
      CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  common::add_checked_option(app, "--wait-timeout-s", opt.wait_timeout_s,
                             "how long the clock waits for every participant to be READY",
                             CLI::Range(0.1, 3600.0));
  common::add_checked_option(app, "--step-timeout-s", opt.step_timeout_s,
                             "a step not acknowledged within this ends the run",
                             CLI::Range(0.01, 3600.0));
  common::add_checked_option(app, "--transport", opt.transport,
                             "transport profile of every process",
                             CLI::IsMember({"loopback", "lan", "discovery-server"}));
  app.add_option("--interface", opt.interface_address,
                 "lan and discovery-server profiles: IPv4 address of this machine's interface "
                 "(used by the clock, the recorder and every node hil-run starts)");
  app.add_option("--peer", opt.peers,
                 "lan profile: unicast discovery peer a.b.c.d[:port] (repeatable)");
  app.add_option("--discovery-server", opt.discovery_server,
                 "discovery-server profile: server address host:port")
      ->capture_default_str();
  app.add_flag("--shm", opt.shm,
               "loopback profile: also Fast DDS's shared-memory transport, for every process "
               "(off by default: docs/transports.md)");
  app.add_option("--security", opt.security,
                 "DDS Security for every process from the keystore DIR (hil-keystore; "
                 "docs/security.md); if DIR does not exist, a throw-away keystore is made in the "
                 "run folder");
  app.add_flag("--no-shm", opt.no_shm,
               "loopback profile: UDPv4 on 127.0.0.1 only (the default; overrides --shm)");
  app.add_flag("--dashboard", opt.dashboard,
               "serve the live dashboard (hil-monitor serve) on 127.0.0.1 during the run; its "
               "address is printed and logged");
  common::add_checked_option(app, "--dashboard-port", opt.dashboard_port,
                             "the dashboard's port (0 = a free one)", CLI::Range(0, 65535));
  common::add_checked_option(
      app, "--dashboard-linger-s", opt.dashboard_linger_s,
      "keep the dashboard up this long after the run, to look at its end (Ctrl-C ends "
      "it sooner)",
      CLI::Range(0.0, 3600.0));
  return rtf_option;
}

std::string format_number(double value, bool exact) {
  char buffer[64];
  if (exact)
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
  else
    std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

std::vector<std::string> transport_arguments(const RunOptions& opt, int domain) {
  std::vector<std::string> args = {"--domain", std::to_string(domain), "--transport",
                                   opt.transport};
  if (!opt.interface_address.empty()) {
    args.insert(args.end(), {"--interface", opt.interface_address});
  }
  for (const auto& peer : opt.peers) args.insert(args.end(), {"--peer", peer});
  if (opt.transport == "discovery-server") {
    args.insert(args.end(), {"--discovery-server", opt.discovery_server});
  }
  if (opt.shm && !opt.no_shm) args.push_back("--shm");
  if (!opt.security.empty()) args.insert(args.end(), {"--security", opt.security});
  return args;
}

std::string required_participants(const RunOptions& opt) {
  std::string required;
  for (const char* name : {common::names::kPlant, common::names::kActuator,
                           common::names::kController, common::names::kRecorder}) {
    if (opt.realtime.is_free_running(name)) {
      continue;  // a rig is outside the barrier
    }
    required += (required.empty() ? "" : ",") + std::string(name);
  }
  for (const auto& name : opt.expect) required += "," + name;
  return required;
}

namespace {

// The clock's own flags after the common ones: the barrier, its timeouts and pacing.
std::vector<std::string> clock_arguments(const RunOptions& opt) {
  std::vector<std::string> args = {"--wait-timeout-s", format_number(opt.wait_timeout_s, true),
                                   "--step-timeout-s", format_number(opt.step_timeout_s, true),
                                   "--required",       required_participants(opt)};
  if (opt.rtf_given) args.insert(args.end(), {"--rtf", format_number(opt.rtf, true)});
  if (opt.window > 0) args.insert(args.end(), {"--window", std::to_string(opt.window)});
  const auto realtime_args = common::realtime_arguments(opt.realtime);
  args.insert(args.end(), realtime_args.begin(), realtime_args.end());
  return args;
}

}  // namespace

RunPlan make_run_plan(const RunOptions& opt, const std::string& run_dir, int domain,
                      const std::string& bin) {
  RunPlan plan;
  plan.run_dir = run_dir;
  plan.scenario_file = run_dir + "/scenario.toml";
  plan.domain = domain;
  plan.transport_args = transport_arguments(opt, domain);
  plan.external = std::set<std::string>(opt.external.begin(), opt.external.end());
  auto make_child = [&](const std::string& name, const std::vector<std::string>& extra) {
    Child child;
    child.name = name;
    child.argv = {bin + "/hil-" + name, "--scenario", plan.scenario_file};
    child.argv.insert(child.argv.end(), plan.transport_args.begin(), plan.transport_args.end());
    child.argv.insert(child.argv.end(),
                      {"--log-level", opt.log_level, "--log-file", run_dir + "/" + name + ".log"});
    child.argv.insert(child.argv.end(), extra.begin(), extra.end());
    child.console_path = run_dir + "/" + name + ".stderr";
    return child;
  };
  plan.children.push_back(make_child(common::names::kClock, clock_arguments(opt)));
  for (const char* name : kNodeNames) {
    if (plan.external.count(name) == 0) plan.children.push_back(make_child(name, {}));
  }
  return plan;
}

std::string external_instructions(const RunPlan& plan, const RunOptions& opt,
                                  const std::string& bin) {
  std::string text;
  for (const char* name : kNodeNames) {
    if (plan.external.count(name) == 0) continue;
    std::vector<std::string> command = {bin + "/hil-" + std::string(name), "--scenario",
                                        plan.scenario_file};
    command.insert(command.end(), plan.transport_args.begin(), plan.transport_args.end());
    text += "hil-run: the " + std::string(name) + " is external: start it yourself within " +
            format_number(opt.wait_timeout_s) + " s (on another machine: copy " +
            plan.scenario_file +
            " there, or leave out --scenario to take the run's configuration; use a transport "
            "that reaches this machine):\n  " +
            common::join_command(command) + "\n";
    if (opt.transport != "loopback" && !opt.interface_address.empty()) {
      // --interface above is this machine's address; the node needs its own.
      const std::string peer =
          opt.transport == "lan" ? " --peer " + opt.interface_address : std::string();
      text += "  (on another machine: --interface <that machine's address>" + peer + ")\n";
    }
  }
  for (const auto& name : opt.expect) {
    std::vector<std::string> command = {bin + "/hil-monitor"};
    command.insert(command.end(), plan.transport_args.begin(), plan.transport_args.end());
    command.insert(command.end(), {"record", "--barrier", "--name", name, "--out", "DIR"});
    text += "hil-run: the clock expects '" + name + "' in the barrier: start it yourself within " +
            format_number(opt.wait_timeout_s) + " s, e.g.:\n  " + common::join_command(command) +
            "\n";
  }
  return text;
}

common::NodeOptions recorder_node_options(const RunPlan& plan, const RunOptions& opt) {
  common::NodeOptions node_options;
  node_options.common.domain_id = plan.domain;
  node_options.common.transport = opt.transport;
  node_options.common.interface_address = opt.interface_address;
  node_options.common.discovery_server = opt.discovery_server;
  node_options.common.log_level = opt.log_level;
  node_options.common.log_file = plan.run_dir + "/recorder.log";
  node_options.common.scenario = plan.scenario_file;
  node_options.transport_extras.peers = opt.peers;
  // The recorder reads over the shared-memory transport, never data-sharing: a SIGKILLed writer
  // (a crashed node) can leave its data-sharing pool's interprocess mutex locked, and Fast DDS
  // 2.9.1's data-sharing listener then throws "Interprocess mutex timeout when locking" from its
  // own thread, which aborts hil-run (seen in distributed.kill_actuator, with the backtrace).
  node_options.transport_extras.no_data_sharing = true;
  node_options.transport_extras.shm = opt.shm;
  node_options.transport_extras.no_shm = opt.no_shm;
  node_options.transport_extras.security = opt.security;
  node_options.config_timeout_s = opt.wait_timeout_s + 5.0;
  return node_options;
}

common::NodeTiming recorder_timing(const RunOptions& opt) {
  common::NodeTiming timing;
  timing.config_timeout =
      std::chrono::milliseconds(static_cast<std::int64_t>((opt.wait_timeout_s + 5.0) * 1000));
  timing.match_timeout = timing.config_timeout;
  return timing;
}

std::int64_t run_deadline_ns(const RunOptions& opt, const common::Scenario& scenario,
                             std::int64_t start_ns) {
  const double dt_s = static_cast<double>(scenario.dt_ns()) * 1e-9;
  const double run_budget_s =
      static_cast<double>(scenario.steps()) * (0.005 + (opt.rtf > 0 ? dt_s / opt.rtf * 1.5 : 0.0) +
                                               (opt.realtime.realtime() ? dt_s * 1.5 : 0.0));
  return start_ns + static_cast<std::int64_t>((opt.wait_timeout_s + 30.0 + run_budget_s) * 1e9);
}

void remove_previous_outputs(const std::string& dir) {
  std::error_code ec;
  for (const char* file :
       {"metrics.json", "timeseries.csv", "figures.gp", "fig1_tracking.png", "fig2_theta_q.png",
        "fig3_control.png", "fig5_adaptive.png", "hil-run.log"}) {
    fs::remove(fs::path(dir) / file, ec);
  }
  for (const char* name : {"clock", "plant", "actuator", "controller", "recorder"}) {
    fs::remove(fs::path(dir) / (std::string(name) + ".log"), ec);
    fs::remove(fs::path(dir) / (std::string(name) + ".stderr"), ec);
  }
}

}  // namespace hil::launcher
