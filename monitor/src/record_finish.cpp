// hil-monitor record's end: how the recording ended, metrics.json, the MCAP file renamed into
// place, the summary line and exit status, and the teardown in order.
#include <cstdio>
#include <filesystem>

#include <spdlog/fmt/fmt.h>

#include "hil/recorder/run_record.hpp"
#include "record_parts.hpp"

namespace hil::monitor {

namespace fs = std::filesystem;

// How the recording ended, for metrics.json and the summary line (after both files are closed).
std::string RecordSession::end_reason() const {
  const std::string mcap_error = recording_->error();
  const bool interrupted = status_ == common::kExitInterrupted && !duration_reached_.load();
  if (!mcap_error.empty()) return "failed: " + mcap_error;
  if (duration_reached_.load()) return "duration";
  if (interrupted) return "interrupted";
  if (status_ == common::kExitOk) return "completed";
  return "failed" + (error_.empty() ? std::string() : ": " + error_);
}

// metrics.json: hil-run's metrics of the recorded steps plus what the recording saw.
nlohmann::json RecordSession::metrics(const std::string& end_reason, std::uint64_t missing) const {
  const std::int64_t tick0 = recorder_->tick0_ns();
  const std::int64_t last = recorder_->last_step_ns();
  const double wall_time_s =
      last > 0 ? static_cast<double>(last - (tick0 > 0 ? tick0 : found_ns_)) * 1e-9 : 0.0;
  nlohmann::json m = recorder_->metrics().finish(wall_time_s, recorder_->complete(), end_reason);
  m["mode"] = "hil-monitor record";
  m["recorder"] = ro_.name;
  m["barrier"] = ro_.barrier;
  m["run_id"] = fmt::format("{:016x}", config_.run_id());
  m["domain_id"] = node_options_.common.domain_id;
  m["clock_mode"] = config_.mode() == hil::CLOCK_MODE_REALTIME ? "realtime" : "lockstep";
  m["steps_expected"] = recorder_->steps_expected();
  m["steps_recorded"] = recorder_->steps_recorded();
  m["steps_missing"] = missing;
  m["samples_per_topic"] = recording_->samples_per_topic();
  m["mcap_file"] = kMcapName;
  m["mcap_messages"] = recording_->messages();
  m["mcap_chunks"] = recording_->chunks();
  m["rejected_samples"] = recorder_->rejected();
  m["max_rss_kb"] = common::peak_rss_kb();
  return m;
}

// Closes both files, renames the MCAP file into place, writes metrics.json and says in one line
// what was recorded. Returns the exit status.
int RecordSession::finish() {
  poll_target_.store(nullptr);
  recorder_->close();
  recording_->close();
  const std::string mcap_error = recording_->error();
  const std::string reason = end_reason();
  const std::uint64_t expected_steps = recorder_->steps_expected();
  const std::uint64_t recorded = recorder_->steps_recorded();
  // Missing: every step of a finished run without its row; of a run left early, the steps given up
  // before the point where the recording stopped.
  const std::uint64_t missing =
      status_ == common::kExitOk && !duration_reached_.load() && reason == "completed"
          ? expected_steps - recorded
          : recorder_->next_step() - recorded;
  const nlohmann::json m = metrics(reason, missing);
  std::string final_error;
  if (mcap_error.empty()) {
    std::error_code ec;
    fs::rename(mcap_part_, mcap_path_, ec);
    if (ec) final_error = mcap_part_ + ": cannot rename to " + mcap_path_ + ": " + ec.message();
  } else {
    final_error = mcap_error;
  }
  try {
    common::write_file_atomic(ro_.out + "/metrics.json", m.dump(2) + "\n");
  } catch (const std::exception& e) {
    if (final_error.empty()) final_error = e.what();
  }
  std::fprintf(stderr,
               "hil-monitor record: %s: run %016llx %s, %llu of %llu steps recorded, %llu "
               "missing, %llu MCAP messages (%s)\n",
               ro_.out.c_str(), static_cast<unsigned long long>(config_.run_id()), reason.c_str(),
               static_cast<unsigned long long>(recorded),
               static_cast<unsigned long long>(expected_steps),
               static_cast<unsigned long long>(missing),
               static_cast<unsigned long long>(recording_->messages()),
               ro_.barrier ? "in the barrier" : "best effort");
  if (!final_error.empty()) std::fprintf(stderr, "hil-monitor record: %s\n", final_error.c_str());

  int exit_status = status_;
  if (duration_reached_.load() && status_ == common::kExitInterrupted) {
    exit_status = common::kExitOk;
  }
  if (!final_error.empty() && exit_status == common::kExitOk) exit_status = common::kExitFailure;
  return exit_status;
}

// The participant first: its readers are deleted, so no callback runs into what follows.
void RecordSession::close() {
  tick_reader_ = {};
  command_reader_ = {};
  reference_reader_ = {};
  control_reader_ = {};
  ack_reader_ = {};
  status_reader_ = {};
  config_reader_ = {};
  runtime_.reset();
  recorder_.reset();
  recording_.reset();
}

}  // namespace hil::monitor
