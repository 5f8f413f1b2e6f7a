// hil-monitor report (issue 6): placeholder until its part lands.
#include "hil/monitor/commands.hpp"

namespace hil::monitor {

Command add_report_command(CLI::App& app) {
  Command command;
  command.subcommand = app.add_subcommand("report", "not implemented yet");
  command.run = [] {
    std::fprintf(stderr, "hil-monitor report: not implemented yet\n");
    return 1;
  };
  return command;
}

}  // namespace hil::monitor
