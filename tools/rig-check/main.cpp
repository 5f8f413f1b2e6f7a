// hil-rig-check: a conformance check of one participant of the loop (plant, actuator or
// controller) against the testbench's contract (docs/rig-check.md, docs/rig-integration.md).
// It runs the rest of the loop around the participant (hil-run --external ROLE, in its own process
// group, on a free domain, into an output folder of its own), watches the run with its own
// best-effort observer participant, and reports PASS, FAIL or SKIP per contract item with a
// one-line reason, then a verdict.
//
//   hil-rig-check plant -- hil-plant                                  # it starts the participant
//   hil-rig-check plant --mode realtime --free-running -- my-rig --domain {domain}
//   hil-rig-check controller                                          # you start it by hand
//
// Exit status: 0 every item passed (or was skipped), 1 an item failed, 2 bad usage, 130
// interrupted.
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "check_parts.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"

namespace hil::rig_check {

void say(const std::string& text) {
  std::fprintf(stderr, "hil-rig-check: %s\n", text.c_str());
  std::fflush(stderr);
}

std::string number(double value, bool exact) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, exact ? "%.17g" : "%g", value);
  return buffer;
}

namespace {

// --- the command line --------------------------------------------------------------------------

// The participant's command follows "--": everything after it is its, untouched by CLI11. Sets
// `own_argc` to the arguments before it; returns the exit status if the command line is bad, -1.
int split_participant_command(int argc, char** argv, Options& opt, int& own_argc) {
  own_argc = argc;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--") == 0) {
      own_argc = i;
      for (int j = i + 1; j < argc; ++j) opt.command.emplace_back(argv[j]);
      if (opt.command.empty()) {
        say("nothing after '--': give the participant's command, or leave out '--' to start it "
            "by hand");
        return common::kExitUsage;
      }
      break;
    }
  }
  return -1;
}

// hil-rig-check's own flags (before "--"): the exit status if parsing ended the program, else -1.
int parse_options(int argc, char** argv, Options& opt) {
  CLI::App app{
      "hil-rig-check: check one participant (plant, actuator or controller) against the "
      "testbench's contract. It runs the rest of the loop around it (hil-run --external ROLE on a "
      "free domain), watches the run, and reports PASS/FAIL/SKIP per contract item "
      "(docs/rig-check.md).\n\n"
      "  hil-rig-check ROLE [options] -- COMMAND ARGS...   it starts the participant: {domain} in "
      "ARGS becomes the run's domain (without one, --domain D is substituted or appended), "
      "{scenario} the run's scenario file\n"
      "  hil-rig-check ROLE [options]                      it prints the domain and waits for you "
      "to start the participant (--wait-timeout-s)\n\n"
      "Exit status: 0 every item passed (or was skipped), 1 an item failed, 2 bad usage, 130 "
      "interrupted."};
  app.add_option("role", opt.role, "the participant's role: plant, actuator or controller")
      ->required();
  app.add_option("--mode", opt.mode,
                 "lockstep: the participant in the barrier, virtual time; realtime: wall-clock "
                 "ticks (with --free-running: a free-running rig)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_flag("--free-running", opt.free_running,
               "the participant runs free on its own wall clock (needs --mode realtime)");
  app.add_option("--scenario", opt.scenario,
                 "scenario file (default: Example 9 shortened to 3 s, evaluated over [1, 3] s)");
  app.add_option("--out", opt.out,
                 "output folder (default: a new folder in $TMPDIR, removed if every item passed)");
  app.add_option("--json", opt.json, "also write the report as JSON to this file");
  app.add_option("--domain", opt.domain, "DDS domain of the run (default: a free one)")
      ->check(CLI::Range(0, 232));
  app.add_option("--wait-timeout-s", opt.wait_timeout_s,
                 "how long the clock waits for the participant to be READY")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--freeze-ms", opt.freeze_ms,
                 "item 8: how long the actuator is stopped in mid-run (free-running plant)")
      ->check(CLI::Range(1, 5000))
      ->capture_default_str();
  return common::parse_command_line(app, argc, argv);
}

}  // namespace
}  // namespace hil::rig_check

int main(int argc, char** argv) {
  using namespace hil::rig_check;
  Options opt;
  int own_argc = argc;
  if (const int status = split_participant_command(argc, argv, opt, own_argc); status >= 0) {
    return status;
  }
  if (const int status = parse_options(own_argc, argv, opt); status >= 0) return status;
  RigCheck check(std::move(opt));
  for (const auto step :
       {&RigCheck::check_usage, &RigCheck::load_check_scenario, &RigCheck::make_output_folder,
        &RigCheck::set_up, &RigCheck::start_hil_run, &RigCheck::start_participant,
        &RigCheck::supervise, &RigCheck::wait_for_participant_end, &RigCheck::report}) {
    if (const int status = (check.*step)(); status >= 0) return status;
  }
  return hil::common::kExitOk;  // not reached: report() always ends the check
}
