// Process conventions shared by every executable of the testbench: common command-line flags,
// named loggers, and clean shutdown on SIGINT/SIGTERM.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <CLI/CLI.hpp>

namespace hil::common {

// Flags every node accepts. A tool registers only the groups it needs.
struct CommonOptions {
  int domain_id = 0;                   // --domain: DDS domain id, 0..232
  std::string transport = "loopback";  // --transport: loopback | lan | discovery-server
  std::string interface_address;       // --interface: lan profile, address of the interface to use
  std::string discovery_server = "127.0.0.1:11811";  // --discovery-server host:port
  std::string log_level = "info";  // --log-level: trace|debug|info|warn|error|critical|off
  std::string log_file;            // --log-file: also write the log here
  std::string scenario;            // --scenario: scenario file
};

enum OptionGroup : unsigned {
  kDdsOptions = 1u,      // --domain --transport --interface --discovery-server
  kLogOptions = 2u,      // --log-level --log-file
  kScenarioOption = 4u,  // --scenario
  kAllOptions = 7u,
};

// Registers the chosen groups of common flags on `app`, with checked values.
void add_common_options(CLI::App& app, CommonOptions& options, unsigned groups = kAllOptions);

// Registers the option `name` on `app`: its value checked by `check` (CLI::Range, CLI::IsMember,
// ...), its default shown by --help.
template <typename T>
CLI::Option* add_checked_option(CLI::App& app, const std::string& name, T& value,
                                const std::string& help, const CLI::Validator& check) {
  return app.add_option(name, value, help)->check(check)->capture_default_str();
}

// Parses argv with CLI11 and returns the process exit status to use if parsing ended the program
// (--help: 0; a bad flag: 2, after a message naming it), or -1 to go on.
int parse_command_line(CLI::App& app, int argc, char** argv);

// A named spdlog logger ("plant", "clock", ...) writing to stderr and, if `log_file` is not
// empty, to that file. The level name must be one of spdlog's; it was checked by the flag.
std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& level,
                                            const std::string& log_file = "");

// An argument as one POSIX shell word: as it is when it holds only [A-Za-z0-9-_./:=,+@], else in
// single quotes (a ' as '\''). join_command: the words of argv joined by spaces, to print a command
// a user can paste.
std::string shell_quote(const std::string& arg);
std::string join_command(const std::vector<std::string>& argv);

// The running executable (/proc/self/exe), and its folder: where a launcher finds its sibling
// programs. "" and "." if /proc cannot tell.
std::string executable_path();
std::string executable_dir();

// Process-wide shutdown request set by SIGINT or SIGTERM. install() once at start; the handler only
// sets an atomic flag, the main loop polls it (never blocks without a bound) and deletes its DDS
// entities on the way out, so no /dev/shm files are left behind.
class Shutdown {
 public:
  static void install();
  static bool requested();
  static int signal_number();                  // the signal that asked, 0 if none
  static void request(int signal_number = 0);  // e.g. from a test or on an internal fatal error
  // Sleeps until shutdown is requested or `timeout` has passed; returns requested().
  static bool wait_for(std::chrono::milliseconds timeout);
};

// Bounds a process's teardown: after `limit`, the process exits with `exit_code` even if deleting
// its DDS entities hangs (seen once in Fast DDS 2.9.1 after a clean run). Call once, just before
// teardown.
void exit_if_teardown_hangs(int exit_code,
                            std::chrono::milliseconds limit = std::chrono::seconds(5));

// Ends the process now with `exit_code`: flushes every spdlog logger and stdio, then _Exit, so no
// destructor runs and no DDS participant is deleted. For a process whose participants were
// retired (dds::retire_participants_on_destroy, UDP only: nothing is left behind), once they
// are. Why: deleting a participant announces its removal, and Fast DDS 2.9.1
// can abort on an assertion when a peer's removal and that peer's lease timer meet
// (PDP::check_remote_participant_liveliness, seen in the exiting controller of a clean run):
// without the announcement, peers drop the proxy when its lease expires, on the timer's own
// thread (docs/transports.md).
[[noreturn]] void exit_skipping_teardown(int exit_code);

// This process's peak resident set size (VmHWM of /proc/self/status) in kB, 0 if unknown.
long peak_rss_kb();

// CLOCK_MONOTONIC in ns (the wall-clock time base of the testbench's timing statistics).
std::int64_t monotonic_ns();

// Exit codes used by every executable.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,       // the run failed (a peer died, a fault, a timeout)
  kExitUsage = 2,         // bad command line or bad scenario file
  kExitInterrupted = 130  // stopped by SIGINT/SIGTERM before the end
};

}  // namespace hil::common
