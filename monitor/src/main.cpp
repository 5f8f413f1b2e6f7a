// hil-monitor: see the testbench's topics live (docs/monitor.md). A read-only participant: it
// never writes, and it is not in the barrier, so it never slows a run (a slow monitor loses its
// own samples, not the loop's).
//   hil-monitor list [--wait-s S] [--expect NAME,...] [--expect-topic TOPIC:W:R]
//       participants (from their status) and topics (discovery)
//   hil-monitor echo TOPIC [--count N]                 samples as text with units
//   hil-monitor hz TOPIC [--count N] [--duration-s S]  rate and inter-arrival jitter, per second
//   hil-monitor watch [--count N] [--duration-s S]     the loop at a glance
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "hil/common/dds/transport.hpp"
#include "hil/framework/node.hpp"
#include "hil/monitor/commands.hpp"
#include "live_commands.hpp"

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-monitor: the testbench's topics, live (docs/monitor.md)"};
  NodeOptions options;
  add_common_options(app, options.common, kAllOptions);
  hdds::add_transport_extra_options(app, options.transport_extras);
  app.require_subcommand(1);
  double wait_s = 2.0, timeout_s = 10.0, duration_s = 0.0, window_s = 1.0;
  std::uint64_t count = 0;
  std::string topic;
  auto* list = app.add_subcommand("list", "participants and topics, discovered live");
  hil::monitor::add_bounded_option(list, "--wait-s", wait_s,
                                   "how long to listen before printing; with --expect or "
                                   "--expect-topic, the most it waits for them",
                                   0.1, 600.0);
  std::vector<std::string> expect, expect_topics;
  list->add_option("--expect", expect,
                   "print as soon as a status of each of these participants was seen (NAME,... or "
                   "repeated); exit 1 if one is missing after --wait-s")
      ->delimiter(',');
  list->add_option("--expect-topic", expect_topics,
                   "TOPIC[:W[:R]]: print as soon as at least W writers and R readers of TOPIC "
                   "were discovered (default 1 and 1; repeatable); exit 1 if not after --wait-s");
  auto* echo = app.add_subcommand("echo", "print the samples of a topic, with units");
  echo->add_option("topic", topic, "topic name, e.g. hil/plant/state")->required();
  echo->add_option("--count,-n", count, "stop after N samples (0 = until the timeout or ^C)");
  hil::monitor::add_bounded_option(echo, "--timeout-s", timeout_s,
                                   "stop after this long (0 = never)", 0.0, 1e6);
  auto* hz = app.add_subcommand("hz", "rate and inter-arrival jitter of a topic");
  hz->add_option("topic", topic, "topic name")->required();
  hil::monitor::add_bounded_option(hz, "--duration-s", duration_s,
                                   "stop after this long (0 = until ^C)", 0.0, 1e6,
                                   hil::monitor::ShowDefault::kNo);
  hz->add_option("--count,-n", count,
                 "stop after N samples (0 = no limit); exit 1 if fewer came by --duration-s");
  hil::monitor::add_bounded_option(hz, "--window-s", window_s, "length of each report's window",
                                   0.05, 600.0);
  double period_s = 0.5;
  bool plain = false;
  auto* watch = app.add_subcommand("watch", "the loop at a glance: latest values, rate, states");
  hil::monitor::add_bounded_option(watch, "--duration-s", duration_s,
                                   "stop after this long (0 = until ^C)", 0.0, 1e6,
                                   hil::monitor::ShowDefault::kNo);
  hil::monitor::add_bounded_option(watch, "--period-s", period_s, "refresh period", 0.05, 60.0);
  watch->add_flag("--plain", plain, "two lines per refresh instead of redrawing the screen");
  watch->add_option("--count,-n", count,
                    "stop after N full refreshes (0 = no limit): each with a newer step from all "
                    "three loop topics, a whole step in the metrics and a status from the clock "
                    "and every participant in the run's barrier; exit 1 if fewer by --duration-s");
  double metrics_window_s = 2.0;
  hil::monitor::add_bounded_option(watch, "--window-s", metrics_window_s,
                                   "window of the live control metrics", 0.01, 3600.0);
  const hil::monitor::Command more[] = {
      hil::monitor::add_record_command(app, options),
      hil::monitor::add_serve_command(app, options),
      hil::monitor::add_report_command(app),
  };
  if (const int status = parse_command_line(app, argc, argv); status >= 0) return status;
  Shutdown::install();
  // A monitor comes and goes while runs go on: over UDP its participant is retired, not deleted,
  // and the process ends without announcing its removal to the run's processes
  // (hil::common::exit_skipping_teardown says why).
  hdds::retire_participants_on_destroy();
  const int status = [&]() -> int {
    try {
      for (const auto& command : more) {
        if (command.subcommand->parsed()) return command.run();
      }
      if (list->parsed()) return hil::monitor::run_list(options, wait_s, expect, expect_topics);
      if (echo->parsed()) return hil::monitor::run_echo(options, topic, count, timeout_s);
      if (watch->parsed())
        return hil::monitor::run_watch(options, duration_s, period_s, plain || !isatty(1),
                                       metrics_window_s, count);
      return hil::monitor::run_hz(options, topic, duration_s, window_s, count);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil-monitor: %s\n", e.what());
      return kExitFailure;
    }
  }();
  if (hdds::participants_retired()) exit_skipping_teardown(status);
  return status;
}
