// hil-rig-check's last step: the items judged, and the report on stdout, as report.txt and
// report.json in the output folder and as --json (docs/rig-check.md).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <spdlog/spdlog.h>

#include "check_parts.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::rig_check {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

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

}  // namespace hil::rig_check
