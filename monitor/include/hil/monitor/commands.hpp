// The subcommands of hil-monitor that live in their own source files (record, serve, report).
// Each registers its options on the application and returns the function main calls when the
// subcommand was given; the function returns the process's exit status (docs/conventions.md).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "hil/framework/node.hpp"

namespace hil::monitor {

struct Command {
  CLI::App* subcommand = nullptr;
  std::function<int()> run;
};

// `options` holds the common transport flags; it is filled by the parse and read when run() is
// called, so a command keeps a reference, not a copy.
Command add_record_command(CLI::App& app, const common::NodeOptions& options);  // record.cpp
Command add_serve_command(CLI::App& app, const common::NodeOptions& options);   // serve.cpp
Command add_report_command(CLI::App& app);                                      // report.cpp

// Whether --help shows an option's default value (hidden where 0 means "off").
enum class ShowDefault { kYes, kNo };

// A number option limited to [lo, hi] (CLI::Range of the bounds' type, which names it in --help).
template <class T, class Bound>
CLI::Option* add_bounded_option(CLI::App* app, const std::string& name, T& value,
                                const std::string& help, Bound lo, Bound hi,
                                ShowDefault show_default = ShowDefault::kYes) {
  CLI::Option* option = app->add_option(name, value, help)->check(CLI::Range(lo, hi));
  if (show_default == ShowDefault::kYes) option->capture_default_str();
  return option;
}

}  // namespace hil::monitor
