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
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"
#include "hil/launcher/supervisor.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"
#include "judge.hpp"
#include "observer.hpp"

#ifndef HIL_RIG_CHECK_SCENARIO
#define HIL_RIG_CHECK_SCENARIO "scenarios/example9-deadzone.toml"
#endif

namespace {

using namespace hil::rig_check;
namespace fs = std::filesystem;
namespace common = hil::common;
namespace launcher = hil::launcher;
using common::monotonic_ns;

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

void say(const std::string& text) {
  std::fprintf(stderr, "hil-rig-check: %s\n", text.c_str());
  std::fflush(stderr);
}

// "%g" for people, "%.17g" (exact) for command lines.
std::string number(double value, bool exact = false) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, exact ? "%.17g" : "%g", value);
  return buffer;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void replace_all(std::string& text, const std::string& what, const std::string& with) {
  for (std::size_t at = text.find(what); at != std::string::npos;
       at = text.find(what, at + with.size())) {
    text.replace(at, what.size(), with);
  }
}

// The participant's command line for domain D: {domain} and {scenario} replaced; without a
// {domain}, an existing --domain X (or --domain=X) gets D, else --domain D is appended.
std::vector<std::string> participant_command(std::vector<std::string> argv, int domain,
                                             const std::string& scenario, std::string& note) {
  const std::string d = std::to_string(domain);
  bool placeholder = false;
  for (auto& arg : argv) {
    if (arg.find("{domain}") != std::string::npos) placeholder = true;
    replace_all(arg, "{domain}", d);
    replace_all(arg, "{scenario}", scenario);
  }
  if (placeholder) return argv;
  for (std::size_t i = 1; i < argv.size(); ++i) {
    if (argv[i] == "--domain" && i + 1 < argv.size()) {
      if (argv[i + 1] != d) note = "its --domain " + argv[i + 1] + " replaced by " + d;
      argv[i + 1] = d;
      return argv;
    }
    if (argv[i].rfind("--domain=", 0) == 0) {
      note = "its " + argv[i] + " replaced by --domain=" + d;
      argv[i] = "--domain=" + d;
      return argv;
    }
  }
  argv.insert(argv.end(), {"--domain", d});
  return argv;
}

// An executable named without a '/' is looked up in PATH.
std::string resolve_executable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    return ::access(name.c_str(), X_OK) == 0 ? fs::absolute(name).string() : "";
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    struct stat info {};
    if (::stat(candidate.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return "";
}

long parent_of(long pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1;
  std::istringstream rest(text.substr(close + 1));
  std::string state;
  long ppid = -1;
  rest >> state >> ppid;
  return ppid;
}

// The process exists and is not a zombie (an exited child its parent has not reaped yet).
bool alive(long pid) {
  if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM)) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const auto close = text.rfind(')');
  return close == std::string::npos || close + 2 >= text.size() || text[close + 2] != 'Z';
}

std::string local_host() {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return host;
}

void sleep_until(std::int64_t deadline_ns) {
  const timespec ts{static_cast<time_t>(deadline_ns / kSecond),
                    static_cast<long>(deadline_ns % kSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// The actuator held with SIGSTOP: always continued, whatever happens (item 8).
class FrozenProcess {
 public:
  ~FrozenProcess() { release(); }
  void stop(long pid) {
    pid_ = pid;
    ::kill(static_cast<pid_t>(pid_), SIGSTOP);
  }
  void release() {
    if (pid_ > 0) ::kill(static_cast<pid_t>(pid_), SIGCONT);
    pid_ = 0;
  }

 private:
  long pid_ = 0;
};

// --- the run folder ----------------------------------------------------------------------------

// timeseries.csv: the role's columns of every recorded row (the recorder reads reliably).
void read_series(const std::string& path, Role role, RunFacts& run) {
  std::ifstream in(path);
  if (!in) return;
  run.series_found = true;
  std::string header;
  std::getline(in, header);
  std::vector<std::string> columns;
  {
    std::stringstream h(header);
    for (std::string c; std::getline(h, c, ',');) columns.push_back(c);
  }
  struct Check {
    std::string column;
    bool bounded;  // |value| <= pi/2 (rad, or rad/s for q)
    std::size_t index;
  };
  std::vector<Check> checks;
  auto want = [&](const char* name, bool bounded) {
    const auto at = std::find(columns.begin(), columns.end(), name);
    if (at != columns.end()) {
      checks.push_back({name, bounded, static_cast<std::size_t>(at - columns.begin())});
    }
  };
  switch (role) {
    case Role::kPlant:
      want("gamma_rad", true);
      want("theta_rad", true);
      want("alpha_rad", true);
      want("q_radps", true);
      want("d_w_radps", false);
      want("d_n_radps2", false);
      break;
    case Role::kActuator:
      want("delta_rad", true);
      break;
    case Role::kController:
      want("u_rad", true);
      want("gamma_d_rad", true);
      break;
  }
  constexpr double kHalfPi = 3.14159265358979323846 / 2.0;
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::vector<std::string> fields;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    fields.clear();
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    const std::uint64_t expected = run.rows++;
    if (fields.empty() || std::strtoull(fields[0].c_str(), nullptr, 10) != expected) {
      run.rows_in_step_order = false;
    }
    for (const auto& check : checks) {
      if (check.index >= fields.size()) continue;
      const double value = std::strtod(fields[check.index].c_str(), nullptr);
      std::string why;
      if (!std::isfinite(value)) {
        why = check.column + " is " + fields[check.index];
      } else if (check.bounded && std::fabs(value) > kHalfPi) {
        why = check.column + " " + fields[check.index] + " beyond +-90 deg";
      }
      if (std::isfinite(value) && check.bounded) {
        double& max = run.max_abs_deg[check.column];
        max = std::max(max, std::fabs(value) * kDeg);
      }
      if (!why.empty() && run.row_violations++ == 0) {
        run.first_row_violation =
            "step " + (fields.empty() ? std::string("?") : fields[0]) + ": " + why;
      }
    }
  }
}

std::vector<std::string> role_topics(Role role) {
  namespace topics = common::topics;
  switch (role) {
    case Role::kPlant:
      return {topics::kPlantState};
    case Role::kActuator:
      return {topics::kActuatorOutput};
    case Role::kController:
      return {topics::kActuatorCommand, topics::kReference, topics::kDiagnostics};
  }
  return {};
}

RunFacts read_run(const std::string& run_dir, const std::string& console, Role role,
                  const launcher::Child& hil_run) {
  RunFacts run;
  run.hil_run_exit = hil_run.running ? -1 : hil_run.exit_status;
  run.hil_run_exit_ns = hil_run.running ? 0 : hil_run.exit_ns;
  try {
    const std::string text = read_file(run_dir + "/metrics.json");
    if (!text.empty()) {
      run.metrics = nlohmann::json::parse(text);
      run.metrics_found = true;
    }
  } catch (const std::exception& e) {
    spdlog::warn("{}/metrics.json: {}", run_dir, e.what());
  }
  {
    std::ifstream in(console);
    for (std::string line; std::getline(in, line);) {
      const auto at = line.find("the run failed: ");
      if (at != std::string::npos && run.hil_run_error.empty()) {
        run.hil_run_error = line.substr(at + std::strlen("the run failed: "));
      }
    }
  }
  read_series(run_dir + "/timeseries.csv", role, run);
  for (const auto& consumer : consumers_of(role)) {
    std::ifstream in(run_dir + "/" + consumer + ".log");
    std::uint64_t count = 0;
    for (std::string line; std::getline(in, line);) {
      for (const auto& topic : role_topics(role)) {
        if (line.find("rejected " + topic + " sample") != std::string::npos) {
          if (count++ == 0) run.first_rejected_line[consumer] = line;
          break;
        }
      }
    }
    run.rejected_lines[consumer] = count;
  }
  std::ifstream actuator(run_dir + "/actuator.log");
  for (std::string line; std::getline(actuator, line);) {
    const auto at = line.find("safe state: delta");
    if (at != std::string::npos) run.actuator_safe_line = line.substr(at);
  }
  return run;
}

// --- the report --------------------------------------------------------------------------------

nlohmann::json report_json(const Options& opt, const CheckSetup& setup, const Observation& seen,
                           const std::vector<std::string>& command, const std::string& out,
                           const std::vector<Item>& items, bool pass) {
  nlohmann::json j;
  j["tool"] = "hil-rig-check";
  j["role"] = opt.role;
  j["mode"] = opt.mode;
  j["free_running"] = opt.free_running;
  j["domain"] = setup.domain;
  j["run_id"] = seen.config ? nlohmann::json(seen.config->run_id) : nlohmann::json(nullptr);
  j["scenario"] =
      seen.config ? nlohmann::json(seen.config->scenario_name) : nlohmann::json(nullptr);
  j["steps"] = setup.steps;
  j["dt_ns"] = setup.dt_ns;
  j["command"] = command.empty() ? nlohmann::json(nullptr) : nlohmann::json(command);
  j["out"] = out;
  nlohmann::json list = nlohmann::json::array();
  nlohmann::json failed = nlohmann::json::array();
  for (const auto& item : items) {
    list.push_back({{"number", item.number},
                    {"key", item.key},
                    {"result", to_string(item.result)},
                    {"reason", item.reason},
                    {"numbers", item.numbers}});
    if (item.result == Result::kFail) failed.push_back(item.key);
  }
  j["items"] = list;
  j["failed"] = failed;
  j["verdict"] = pass ? "PASS" : "FAIL";
  j["exit_status"] = pass ? 0 : 1;
  return j;
}

std::string report_text(const Options& opt, const CheckSetup& setup, const Observation& seen,
                        const std::vector<std::string>& command, const std::vector<Item>& items,
                        bool pass) {
  std::string text;
  char line[512];
  std::snprintf(line, sizeof line,
                "hil-rig-check: %s, %s%s, domain %d, run %s, scenario %s (%llu steps of %lld ns)\n",
                opt.role.c_str(), opt.mode == "realtime" ? "real time" : "lockstep",
                opt.free_running ? ", free-running" : ", in the barrier", setup.domain,
                seen.config ? std::to_string(seen.config->run_id).c_str() : "-",
                seen.config ? seen.config->scenario_name.c_str() : "-",
                static_cast<unsigned long long>(setup.steps), static_cast<long long>(setup.dt_ns));
  text += line;
  text += "  participant: " +
          (command.empty() ? std::string("started by hand") : common::join_command(command)) + "\n";
  int passed = 0, failed = 0, skipped = 0;
  std::string failed_keys;
  for (const auto& item : items) {
    std::snprintf(line, sizeof line, "  %2d %-12s %s  ", item.number, item.key.c_str(),
                  to_string(item.result));
    text += line + item.reason + "\n";
    if (item.result == Result::kPass) ++passed;
    if (item.result == Result::kSkip) ++skipped;
    if (item.result == Result::kFail) {
      ++failed;
      failed_keys += (failed_keys.empty() ? "" : ", ") + item.key;
    }
  }
  std::snprintf(line, sizeof line, "verdict: %s (%d pass, %d fail, %d skip)%s%s\n",
                pass ? "PASS" : "FAIL", passed, failed, skipped, failed > 0 ? "; failed: " : "",
                failed_keys.c_str());
  text += line;
  return text;
}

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

// The role, --free-running, the participant's executable and hil-run next to this program.
int RigCheck::check_usage() {
  const auto role = parse_role(opt_.role);
  if (!role) {
    say("unknown role '" + opt_.role + "': the role is plant, actuator or controller");
    return common::kExitUsage;
  }
  role_ = *role;
  if (opt_.free_running && opt_.mode != "realtime") {
    say("--free-running needs --mode realtime (a free-running rig runs on the wall clock)");
    return common::kExitUsage;
  }
  if (!opt_.command.empty()) {
    executable_ = resolve_executable(opt_.command.front());
    if (executable_.empty()) {
      say("'" + opt_.command.front() + "': not found or not executable" +
          (opt_.command.front().find('/') == std::string::npos ? " (looked in PATH)" : ""));
      return common::kExitUsage;
    }
  }
  hil_run_path_ = common::executable_dir() + "/hil-run";
  if (::access(hil_run_path_.c_str(), X_OK) != 0) {
    say(hil_run_path_ + ": not found (hil-rig-check runs the hil-run next to itself)");
    return common::kExitFailure;
  }
  return -1;
}

// The scenario: loaded here too (a bad file is bad usage; dt, steps and the watchdog limits).
int RigCheck::load_check_scenario() {
  try {
    if (!opt_.scenario.empty()) {
      scenario_ = common::load_scenario(opt_.scenario);
      scenario_path_ = fs::absolute(opt_.scenario).string();
    } else {
      std::string base = HIL_RIG_CHECK_SCENARIO;
      if (!fs::exists(base)) base = "scenarios/example9-deadzone.toml";
      scenario_ = common::load_scenario(
          base, {"run.duration_s=3", "run.eval_start_s=1", "run.eval_end_s=3"});
      scenario_.name = "example9-rig-check";
      scenario_.description = "Example 9 shortened to 3 s for hil-rig-check";
    }
  } catch (const std::exception& e) {
    say(e.what());
    return common::kExitUsage;
  }
  return -1;
}

// The output folder (a temporary one by default), emptied of an earlier check's consoles.
int RigCheck::make_output_folder() {
  std::string out = opt_.out;
  if (out.empty()) {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern =
        std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/hil-rig-check.XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      say(pattern + ": cannot create the output folder: " + std::strerror(errno));
      return common::kExitFailure;
    }
    out = pattern;
    temporary_ = true;
  } else {
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) {
      say(out + ": cannot create the output folder: " + ec.message());
      return common::kExitFailure;
    }
  }
  out_ = fs::absolute(out).lexically_normal().string();
  run_dir_ = out_ + "/run";
  hil_run_console_ = out_ + "/hil-run.out";
  participant_console_ = out_ + "/participant.out";
  for (const auto& old : {hil_run_console_, participant_console_}) fs::remove(old);
  if (opt_.scenario.empty()) {
    scenario_path_ = out_ + "/scenario.toml";
    common::write_file_atomic(scenario_path_, common::to_toml(scenario_));
  }
  return -1;
}

// The log, the signals, what the judge is told of the check, the domain and the observer.
int RigCheck::set_up() {
  // Our own log (and Fast DDS's warnings through spdlog) goes to a file, not into the report.
  spdlog::set_default_logger(spdlog::basic_logger_mt("rig-check", out_ + "/rig-check.log", true));
  spdlog::set_level(spdlog::level::info);
  spdlog::flush_on(spdlog::level::info);
  common::Shutdown::install();
  ::signal(SIGPIPE, SIG_IGN);

  setup_.role = role_;
  setup_.realtime = opt_.mode == "realtime";
  setup_.free_running = opt_.free_running;
  setup_.dt_ns = scenario_.dt_ns();
  setup_.steps = scenario_.steps();
  setup_.rig_silence_s = scenario_.watchdog.rig_silence_s;
  setup_.wait_timeout_s = opt_.wait_timeout_s;
  setup_.started_participant = !opt_.command.empty();
  setup_.local_host = local_host();

  shm_before_ = launcher::dds_shm_files();
  setup_.domain =
      opt_.domain >= 0
          ? opt_.domain
          : launcher::pick_free_domain(static_cast<std::uint64_t>(::getpid()) ^
                                       static_cast<std::uint64_t>(monotonic_ns() / 1000));
  try {
    observer_ = std::make_unique<Observer>(role_, setup_.domain);
  } catch (const std::exception& e) {
    say(std::string("the observer participant: ") + e.what());
    return common::kExitFailure;
  }
  return -1;
}

// The rest of the loop: hil-run --external ROLE.
int RigCheck::start_hil_run() {
  hil_run_.name = "hil-run";
  hil_run_.argv = {hil_run_path_,
                   scenario_path_,
                   "--external",
                   opt_.role,
                   "--domain",
                   std::to_string(setup_.domain),
                   "--out",
                   run_dir_,
                   "--no-figures",
                   "--wait-timeout-s",
                   number(opt_.wait_timeout_s, true)};
  if (setup_.realtime) hil_run_.argv.insert(hil_run_.argv.end(), {"--mode", "realtime"});
  if (setup_.free_running) {
    hil_run_.argv.insert(hil_run_.argv.end(), {"--free-running", opt_.role});
  }
  hil_run_.console_path = hil_run_console_;
  participant_.name = opt_.role;
  participant_.console_path = participant_console_;
  try {
    launcher::spawn(hil_run_);
  } catch (const std::exception& e) {
    say(e.what());
    return common::kExitFailure;
  }
  say("domain " + std::to_string(setup_.domain) + ", output folder " + out_ + "; hil-run pid " +
      std::to_string(hil_run_.pid) + ": " + common::join_command(hil_run_.argv));
  return -1;
}

// hil-run writes the run's scenario file, then prints the external participant's command: that
// command ("" if hil-run printed none within 20 s).
std::string RigCheck::wait_for_suggestion() {
  std::string suggested;
  const std::string marker = "hil-run: the " + opt_.role + " is external";
  const std::int64_t give_up = monotonic_ns() + 20 * kSecond;
  while (hil_run_.running && suggested.empty() && monotonic_ns() < give_up &&
         !common::Shutdown::requested()) {
    std::ifstream console(hil_run_console_);
    bool next = false;
    for (std::string line; std::getline(console, line);) {
      if (next) {
        suggested = line.substr(line.find_first_not_of(' '));
        break;
      }
      next = line.rfind(marker, 0) == 0;
    }
    if (suggested.empty()) {
      launcher::poll(hil_run_);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  return suggested;
}

// The participant under test: started with the run's domain and scenario, or asked for.
int RigCheck::start_participant() {
  const std::string suggested = wait_for_suggestion();
  if (!opt_.command.empty() && hil_run_.running && !common::Shutdown::requested()) {
    std::string note;
    command_ = participant_command(opt_.command, setup_.domain, run_dir_ + "/scenario.toml", note);
    command_.front() = executable_;
    participant_.argv = command_;
    try {
      launcher::spawn(participant_);
      process_.child_pid = participant_.pid;
      say("started the " + opt_.role + " under test (pid " + std::to_string(participant_.pid) +
          "): " + common::join_command(command_) + (note.empty() ? "" : " (" + note + ")"));
    } catch (const std::exception& e) {
      say(e.what());
      stop_everything();
      return common::kExitFailure;
    }
  } else if (opt_.command.empty()) {
    say("start the " + opt_.role + " under test on domain " + std::to_string(setup_.domain) +
        " within " + number(opt_.wait_timeout_s) + " s; hil-run suggests:\n  " +
        (suggested.empty() ? std::string("(nothing printed)") : suggested));
  }
  return -1;
}

// The participant's pid, checked once while it runs (this host only).
void RigCheck::check_pid_once() {
  if (process_.pid_checked) return;
  const auto st = observer_->latest_role_status();
  if (!st || st->host != setup_.local_host) return;
  process_.pid_checked = true;
  process_.status_pid = st->pid;
  if (!alive(st->pid)) {
    process_.pid_note = "no process " + std::to_string(st->pid) + " on this host";
  } else if (process_.child_pid > 0 &&
             ::getpgid(static_cast<pid_t>(st->pid)) != process_.child_pid) {
    process_.pid_note = "pid " + std::to_string(st->pid) +
                        " is not in the process group of the command hil-rig-check started (" +
                        std::to_string(process_.child_pid) + ")";
  } else {
    process_.pid_ok = true;
    process_.pid_note =
        process_.child_pid > 0 ? "a process of the command it started" : "alive on this host";
  }
}

// Item 8: freeze the actuator in mid-run, once the participant's steps reached a third of the run
// (or a third of the run's time has passed since tick 0), and only while the loop keeps up with
// the clock: an actuator already far behind, frozen on top of it, can fall more than the real-time
// data writers' history (kRealtimeDataDepth samples) behind, and then loses commands for good and
// the run fails for the testbench's reason, not the rig's.
void RigCheck::freeze_if_due(std::int64_t now) {
  const std::int64_t tick0 = observer_->start_ns(setup_.dt_ns);
  if (!freeze_wanted_ || freeze_.done || !freeze_.not_done.empty() || tick0 == 0) return;
  const std::int64_t since_tick0 = now - tick0;
  const std::int64_t ticks = since_tick0 / setup_.dt_ns;
  const std::int64_t lag = ticks - observer_->latest_input_step();
  const bool due = observer_->latest_step() >= static_cast<std::int64_t>(freeze_step_) ||
                   since_tick0 > static_cast<std::int64_t>(freeze_step_) * setup_.dt_ns + 100 * kMs;
  const bool too_late = ticks > static_cast<std::int64_t>(2 * setup_.steps / 3);
  if (observer_->stop_ns() != 0) {
    freeze_.not_done = "the run ended before the freeze point";
  } else if (due && lag > kMaxFreezeLag) {
    freeze_.lag_at_stop = std::max(freeze_.lag_at_stop, lag);
    if (too_late) {
      freeze_.not_done =
          "the loop never kept up with the clock from a third to two thirds of "
          "the run (the actuator's outputs up to " +
          std::to_string(freeze_.lag_at_stop) + " periods behind the clock, more than " +
          std::to_string(kMaxFreezeLag) +
          "): frozen on top of that, the actuator could fall more than the " +
          std::to_string(common::kRealtimeDataDepth) +
          " samples of the real-time history behind and lose commands (a load "
          "of this machine, not the rig's)";
    }
  } else if (due) {
    const auto actuator = observer_->actuator_status();
    const auto config = observer_->config();
    if (!actuator || !config || actuator->run_id != config->run_id) {
      freeze_.not_done = "the actuator's status for this run was not seen";
    } else if (actuator->host != setup_.local_host || parent_of(actuator->pid) != hil_run_.pid) {
      freeze_.not_done = "the actuator's pid " + std::to_string(actuator->pid) +
                         " is not a process of this hil-run (pid " + std::to_string(hil_run_.pid) +
                         ")";
    } else {
      freeze_actuator(actuator->pid, lag);
    }
  }
}

// SIGSTOP for --freeze-ms, then SIGCONT; the samples this observer knew it lost before and 100 ms
// after (a loss shows when the next sample arrives).
void RigCheck::freeze_actuator(long actuator_pid, std::int64_t lag) {
  freeze_.actuator_pid = actuator_pid;
  freeze_.step_at_stop = observer_->latest_step();
  freeze_.lag_at_stop = lag;
  freeze_.lost_at_stop = observer_->lost(0);
  freeze_.stop_ns = monotonic_ns();
  frozen_.stop(actuator_pid);
  sleep_until(freeze_.stop_ns + static_cast<std::int64_t>(opt_.freeze_ms) * kMs);
  frozen_.release();
  freeze_.cont_ns = monotonic_ns();
  sleep_until(freeze_.cont_ns + 100 * kMs);
  freeze_.lost_at_cont = observer_->lost(0);
  freeze_.done = true;
  spdlog::info("item 8: actuator pid {} stopped for {} ms from step {} ({} periods behind)",
               freeze_.actuator_pid, static_cast<double>(freeze_.cont_ns - freeze_.stop_ns) * 1e-6,
               freeze_.step_at_stop, freeze_.lag_at_stop);
}

// Supervision, every 5 ms, all bounded: the freeze of item 8, the participant's pid, the end.
int RigCheck::supervise() {
  const double run_s = static_cast<double>(setup_.steps) * static_cast<double>(setup_.dt_ns) * 1e-9;
  const std::int64_t deadline =
      monotonic_ns() + static_cast<std::int64_t>((opt_.wait_timeout_s + 50.0 +
                                                  static_cast<double>(setup_.steps) * 0.005 +
                                                  (setup_.realtime ? run_s * 1.5 : 0.0)) *
                                                 1e9);
  freeze_wanted_ = role_ == Role::kPlant && setup_.free_running;
  if (freeze_wanted_ && run_s < 1.0) freeze_.not_done = "the run is shorter than 1 s";
  freeze_step_ = setup_.steps / 3;
  bool interrupted = false;
  while (hil_run_.running) {
    const std::int64_t now = monotonic_ns();
    launcher::poll(hil_run_);
    if (participant_.running && launcher::poll(participant_)) process_.exited = true;
    if (common::Shutdown::requested()) {
      interrupted = true;
      break;
    }
    if (now > deadline) {
      timed_out_ = true;
      say("the run exceeded its deadline: stopping it");
      break;
    }
    check_pid_once();
    if (process_.child_pid <= 0 && process_.pid_ok && process_.gone_ns == 0 &&
        !alive(process_.status_pid)) {
      process_.gone_ns = now;
    }
    freeze_if_due(now);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (freeze_wanted_ && !freeze_.done && freeze_.not_done.empty()) {
    freeze_.not_done = observer_->start_ns(setup_.dt_ns) == 0
                           ? "the run did not start"
                           : "the run ended before the freeze point";
  }
  if (interrupted || timed_out_) {
    stop_everything();
    if (interrupted) {
      observer_->close();
      launcher::remove_stale_dds_shm(shm_before_);
      say("interrupted: every process stopped; output folder " + out_);
      return common::kExitInterrupted;
    }
  }
  return -1;
}

// After the run: the participant has 5 s from the end to exit (started by hil-rig-check), or 2 s
// to report its end (by hand); then it is stopped.
int RigCheck::wait_for_participant_end() {
  const std::int64_t end_ns = observer_->stop_ns() != 0 ? observer_->stop_ns() : hil_run_.exit_ns;
  auto final_seen = [&] {
    const auto st = observer_->latest_role_status();
    return st && (st->state == hil::STATE_FINISHED || st->state == hil::STATE_ERROR);
  };
  if (participant_.running) {
    const std::int64_t until = std::max(end_ns, monotonic_ns() - kSecond) + 5 * kSecond + 200 * kMs;
    while (participant_.running && monotonic_ns() < until && !common::Shutdown::requested()) {
      if (launcher::poll(participant_)) process_.exited = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (participant_.running) {
      say("the " + opt_.role + " under test was still running 5 s after the end: stopping it");
      launcher::stop_group(participant_, 3 * kSecond, 2 * kSecond);
      process_.exited = !participant_.running;
    }
  } else if (process_.child_pid <= 0) {
    const std::int64_t until = end_ns + 2 * kSecond + 500 * kMs;
    while (!final_seen() && monotonic_ns() < until && !common::Shutdown::requested()) {
      if (process_.pid_ok && process_.gone_ns == 0 && !alive(process_.status_pid)) {
        process_.gone_ns = monotonic_ns();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  if (process_.child_pid > 0) {
    process_.exit_status = participant_.exit_status;
    process_.exit_ns = participant_.exit_ns;
    process_.exit_text = launcher::describe_exit(participant_);
    process_.console_tail = launcher::tail_lines(participant_console_, 3);
  }
  return -1;
}

// The judgement, on stdout and in the output folder (removed if temporary and every item passed).
int RigCheck::report() {
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last samples in flight
  const Observation seen = observer_->snapshot();
  observer_->close();
  const auto removed = launcher::remove_stale_dds_shm(shm_before_);
  if (!removed.empty())
    spdlog::info("removed {} Fast DDS file(s) left in /dev/shm", removed.size());

  RunFacts run = read_run(run_dir_, hil_run_console_, role_, hil_run_);
  if (timed_out_ && run.hil_run_error.empty())
    run.hil_run_error = "hil-rig-check's deadline passed";
  const std::vector<Item> items = judge(setup_, seen, process_, freeze_, run);
  bool pass = true;
  for (const auto& item : items) pass = pass && item.result != Result::kFail;

  const std::string text = report_text(opt_, setup_, seen, command_, items, pass);
  std::fputs(text.c_str(), stdout);
  const nlohmann::json json = report_json(opt_, setup_, seen, command_, out_, items, pass);
  common::write_file_atomic(out_ + "/report.txt", text);
  common::write_file_atomic(out_ + "/report.json", json.dump(2) + "\n");
  if (!opt_.json.empty()) {
    try {
      common::write_file_atomic(opt_.json, json.dump(2) + "\n");
    } catch (const std::exception& e) {
      say(opt_.json + ": " + e.what());
    }
  }
  if (temporary_ && pass) {
    std::error_code ec;
    fs::remove_all(out_, ec);
  } else {
    std::printf("output folder: %s\n", out_.c_str());
  }
  std::fflush(stdout);
  return pass ? common::kExitOk : common::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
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
  return common::kExitOk;  // not reached: report() always ends the check
}
