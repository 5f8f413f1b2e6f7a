// The parts of hil-rig-check that main.cpp runs (internal to the tool): its options, the check
// step by step (RigCheck: check_start.cpp, check_supervise.cpp, report.cpp), and what the steps use
// of the participant's command, the processes and the host (processes.cpp), and of the run folder
// (run_folder.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "hil/launcher/supervisor.hpp"
#include "hil/scenario/scenario.hpp"
#include "judge.hpp"
#include "observer.hpp"

namespace hil::rig_check {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kSecond = 1'000'000'000;
// Item 8 freezes the actuator only while its outputs are at most this many periods behind the
// clock (a few periods when the machine keeps up; 487 seen under a heavy load).
constexpr std::int64_t kMaxFreezeLag = 50;

struct Options {
  std::string role;
  std::string mode = "lockstep";
  bool free_running = false;
  std::string scenario;
  std::string out;
  std::string json;
  int domain = -1;
  double wait_timeout_s = 15.0;
  int freeze_ms = 200;
  std::vector<std::string> command;
};

// main.cpp: a message on stderr, prefixed with the program's name; a number as text.
void say(const std::string& text);
// "%g" for people, "%.17g" (exact) for command lines.
std::string number(double value, bool exact = false);

// --- processes.cpp: the participant's command, the processes and the host -----------------------

// The participant's command line for domain D: {domain} and {scenario} replaced; without a
// {domain}, an existing --domain X (or --domain=X) gets D, else --domain D is appended.
std::vector<std::string> participant_command(std::vector<std::string> argv, int domain,
                                             const std::string& scenario, std::string& note);
// An executable named without a '/' is looked up in PATH.
std::string resolve_executable(const std::string& name);
// The parent of process `pid`, from /proc (-1 if unknown).
long parent_of(long pid);
// The process exists and is not a zombie (an exited child its parent has not reaped yet).
bool alive(long pid);
std::string local_host();
// Sleeps until `deadline_ns` (CLOCK_MONOTONIC), whatever signals come.
void sleep_until(std::int64_t deadline_ns);

// The actuator held with SIGSTOP: always continued, whatever happens (item 8).
class FrozenProcess {
 public:
  ~FrozenProcess();
  void stop(long pid);
  void release();

 private:
  long pid_ = 0;
};

// --- run_folder.cpp ------------------------------------------------------------------------------

// What the run folder and hil-run's console say of the run, for the judge (RunFacts).
RunFacts read_run(const std::string& run_dir, const std::string& console, Role role,
                  const launcher::Child& hil_run);

// --- the check, step by step -------------------------------------------------------------------

// One check from its parsed command line to its report. main() runs the steps in order; a step
// returns the exit status to end with, or -1 to go on.
class RigCheck {
 public:
  explicit RigCheck(Options opt) : opt_(std::move(opt)) {}

  int check_usage();
  int load_check_scenario();
  int make_output_folder();
  int set_up();
  int start_hil_run();
  int start_participant();
  int supervise();
  int wait_for_participant_end();
  int report();

 private:
  void stop_everything() {
    frozen_.release();
    launcher::stop_group(participant_, 3 * kSecond, 2 * kSecond);
    launcher::stop_group(hil_run_, 3 * kSecond, 2 * kSecond);
  }
  std::string wait_for_suggestion();
  void check_pid_once();
  void freeze_if_due(std::int64_t now);
  void freeze_actuator(long actuator_pid, std::int64_t lag);

  Options opt_;
  Role role_ = Role::kPlant;
  std::string executable_;
  std::string hil_run_path_;
  common::Scenario scenario_;
  std::string scenario_path_;
  bool temporary_ = false;
  std::string out_, run_dir_, hil_run_console_, participant_console_;
  CheckSetup setup_;
  std::set<std::string> shm_before_;
  std::unique_ptr<Observer> observer_;
  launcher::Child hil_run_;
  launcher::Child participant_;
  std::vector<std::string> command_;
  ProcessFacts process_;
  FreezeFacts freeze_;
  FrozenProcess frozen_;
  bool freeze_wanted_ = false;
  std::uint64_t freeze_step_ = 0;
  bool timed_out_ = false;
};

}  // namespace hil::rig_check
