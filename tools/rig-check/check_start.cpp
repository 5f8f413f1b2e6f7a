// hil-rig-check's first steps, up to the participant under test started: the usage checked, the
// scenario loaded, the output folder made, the log, signals and observer set up, hil-run --external
// ROLE started, and the participant started (or asked for).
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include "check_parts.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"
#include "hil/recorder/run_record.hpp"

#ifndef HIL_RIG_CHECK_SCENARIO
#define HIL_RIG_CHECK_SCENARIO "scenarios/example9-deadzone.toml"
#endif

namespace hil::rig_check {

namespace fs = std::filesystem;
using common::monotonic_ns;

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

}  // namespace hil::rig_check
