// hil-monitor record up to the run joined: the run folder prepared, the run's configuration
// accepted (in the barrier exactly when the run expects us there), the barrier's other
// participants READY, and the recording's files opened.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include <spdlog/fmt/fmt.h>

#include "hil/recorder/run_record.hpp"
#include "record_parts.hpp"

namespace hil::monitor {

namespace fs = std::filesystem;

namespace {

// What a recording writes into DIR (and, with --force, replaces).
constexpr const char* kOutputs[] = {"scenario.toml", "timeseries.csv", "metrics.json", kMcapName};

// DIR: refuses an existing non-empty folder without --force, creates it if needed, and proves it
// writable before anything is started. Returns "" or the error; `created` says whether the folder
// is new (removed again if the recording never starts).
std::string prepare_folder(const RecordOptions& ro, bool& created) {
  std::error_code ec;
  created = false;
  if (fs::exists(ro.out, ec)) {
    if (!fs::is_directory(ro.out, ec)) return ro.out + ": exists and is not a folder";
    if (!fs::is_empty(ro.out, ec) && !ro.force) {
      return ro.out + ": folder exists and is not empty (--force records into it, replacing " +
             "scenario.toml, timeseries.csv, metrics.json and " + kMcapName + ")";
    }
  } else {
    fs::create_directories(ro.out, ec);
    if (ec) return ro.out + ": cannot create the folder: " + ec.message();
    created = true;
  }
  const std::string probe = ro.out + "/.hil-record-probe";
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) {
    const std::string why = std::strerror(errno);
    if (created) fs::remove(ro.out, ec);
    created = false;
    return ro.out + ": folder not writable: " + why;
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return "";
}

bool contains(const hil::RunConfig& config, const std::string& name) {
  for (const auto& who : config.required()) {
    if (who.to_string() == name) return true;
  }
  return false;
}

// Waits (bounded) until every participant of the run's barrier but `self` says READY (or RUNNING)
// for this run. Returns "" or what it still waits for.
std::string wait_for_peers_ready(common::NodeRuntime& runtime, const hil::RunConfig& config,
                                 const std::string& self, std::chrono::milliseconds timeout) {
  // The reader lives as long as the participant: its callback owns what it touches.
  struct Seen {
    std::mutex mutex;
    std::map<std::string, hil::LifecycleState> states;
  };
  auto seen = std::make_shared<Seen>();
  const std::uint64_t run_id = config.run_id();
  runtime.participant().make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
      common::topics::kStatus, hdds::status_qos(64),
      [seen, run_id](const hil::ParticipantStatus& s, const hdds::SampleInfo&) {
        if (s.run_id() != run_id) return;
        std::lock_guard<std::mutex> lock(seen->mutex);
        seen->states[s.participant().to_string()] = s.state();
      });
  std::string waiting;
  auto all_ready = [&] {
    std::lock_guard<std::mutex> lock(seen->mutex);
    const auto& states = seen->states;
    waiting.clear();
    for (const auto& who : config.required()) {
      const std::string name = who.to_string();
      if (name == self) continue;
      const auto it = states.find(name);
      if (it != states.end() &&
          (it->second == hil::STATE_READY || it->second == hil::STATE_RUNNING)) {
        continue;
      }
      waiting += (waiting.empty() ? "" : ", ") + name + " (" +
                 (it == states.end() ? std::string("not seen")
                                     : common::lifecycle_state_name(it->second)) +
                 ")";
    }
    return waiting.empty();
  };
  if (runtime.wait_until(all_ready, timeout)) return "";
  if (runtime.ended()) return "the run ended while waiting for its participants";
  all_ready();
  return "the run's participants were not READY within " +
         fmt::format("{:g}", static_cast<double>(timeout.count()) / 1000.0) + " s: " + waiting;
}

}  // namespace

RecordSession::RecordSession(const common::NodeOptions& cli, const RecordOptions& ro)
    : ro_(ro),
      node_options_(cli),
      reliable_(ro.barrier),
      mcap_path_(ro.out + "/" + kMcapName),
      mcap_part_(mcap_path_ + ".part") {
  node_options_.config_timeout_s = ro.wait_s;
  // Never data-sharing, like hil-run's recorder and the monitor: a SIGKILLed writer can leave its
  // pool's interprocess mutex locked, and Fast DDS 2.9.1's data-sharing listener then aborts the
  // reading process; over the shared-memory transport a reader's coming and going costs nothing.
  node_options_.transport_extras.no_data_sharing = true;
  timing_.config_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(ro.wait_s * 1000));
  timing_.match_timeout = std::chrono::milliseconds(10000);
  for (auto& w : written_) w.store(-1);
}

void RecordSession::forget_folder() {
  std::error_code ec;
  if (created_) fs::remove_all(ro_.out, ec);
}

// Before the recording starts: the participant is left, and a folder made for it removed.
int RecordSession::refuse(int status) {
  runtime_.reset();
  forget_folder();
  return status;
}

// DIR exists (or is created) and is writable, before anything is started.
std::optional<int> RecordSession::open_output() {
  if (const std::string error = prepare_folder(ro_, created_); !error.empty()) {
    std::fprintf(stderr, "hil-monitor record: %s\n", error.c_str());
    return error.find("not empty") != std::string::npos ? common::kExitUsage : common::kExitFailure;
  }
  return std::nullopt;
}

// Joins the domain and accepts the run's configuration; the run must expect us in its barrier
// exactly when we record with --barrier.
std::optional<int> RecordSession::join_run() {
  log_ =
      common::make_logger(ro_.name, node_options_.common.log_level, node_options_.common.log_file);
  try {
    runtime_ = std::make_unique<common::NodeRuntime>(ro_.name, node_options_, log_, timing_);
    runtime_->accept_run_config();
  } catch (const common::RunRefused& e) {
    std::fprintf(stderr, "hil-monitor record: %s\n", e.what());
    return refuse(common::kExitUsage);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-monitor record: %s\n", e.what());
    return refuse(common::Shutdown::requested() ? common::kExitInterrupted : common::kExitFailure);
  }
  found_ns_ = common::monotonic_ns();
  config_ = runtime_->run_config();
  const bool expected = contains(config_, ro_.name);
  if (ro_.barrier != expected) {
    std::fprintf(
        stderr,
        ro_.barrier
            ? "hil-monitor record: run %016llx (domain %d) does not expect '%s' in its barrier: "
              "start the run with hil-run --expect %s, or record without --barrier\n"
            : "hil-monitor record: run %016llx (domain %d) expects '%s' in its barrier (hil-run "
              "--expect %s): record with --barrier, or the run waits for it\n",
        static_cast<unsigned long long>(config_.run_id()), node_options_.common.domain_id,
        ro_.name.c_str(), ro_.name.c_str());
    return refuse(common::kExitUsage);
  }
  scenario_ = runtime_->scenario();
  return std::nullopt;
}

// In the barrier: every other participant READY. The nodes wait until their writers have matched
// as many readers as they expect (the plant's state: the controller and the recorder) and count
// any reader: a reader of ours matched first would let a node start before hil-run's recorder is
// matched, and the recorder would miss step 0 (seen: "step 0 not completed within 2 s: no
// acknowledgement from recorder"). So the recorder's readers are created once every other
// participant of the barrier is READY, i.e. past those waits.
std::optional<int> RecordSession::wait_for_peers() {
  if (!ro_.barrier) return std::nullopt;
  const std::string error =
      wait_for_peers_ready(*runtime_, config_, ro_.name, timing_.match_timeout);
  if (error.empty()) return std::nullopt;
  std::fprintf(stderr, "hil-monitor record: %s\n", error.c_str());
  const bool interrupted = common::Shutdown::requested();
  if (!interrupted) runtime_->fail("record: " + error);
  runtime_->wait_status_delivered(std::chrono::milliseconds(500));
  return refuse(interrupted ? common::kExitInterrupted : common::kExitFailure);
}

// The run is there: from here on the folder is written (and closed properly whatever happens).
std::optional<int> RecordSession::open_recording() {
  std::error_code ec;
  for (const char* name : kOutputs) fs::remove(ro_.out + "/" + name, ec);
  try {
    common::write_file_atomic(ro_.out + "/scenario.toml", common::to_toml(scenario_));
    recording_ = std::make_unique<Recording>(mcap_part_);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-monitor record: %s\n", e.what());
    return refuse(common::kExitFailure);
  }
  return std::nullopt;
}

}  // namespace hil::monitor
