// hil-monitor record (issue 6): placeholder until its part lands.
#include "hil/monitor/commands.hpp"

namespace hil::monitor {

Command add_record_command(CLI::App& app, const common::NodeOptions&) {
  Command command;
  command.subcommand = app.add_subcommand("record", "not implemented yet");
  command.run = [] {
    std::fprintf(stderr, "hil-monitor record: not implemented yet\n");
    return 1;
  };
  return command;
}

}  // namespace hil::monitor
