// hil-monitor record (docs/monitor-record.md): a live run into a run folder in hil-sim's format
// (scenario.toml, timeseries.csv, metrics.json) plus recording.mcap, every topic of the contract
// with its IDL schema and each sample's CDR bytes, so the recording opens in Foxglove.
//   --barrier: in the lockstep barrier as participant NAME (the run must expect it: hil-run
//              --expect NAME): reliable readers, step k acknowledged only once its row and every
//              per-step sample of k are written; nothing is lost at full lockstep speed.
//   otherwise: an observer outside the barrier with best-effort readers (a reliable observer can
//              stall the loop, docs/monitor.md): a step whose samples did not all arrive is left
//              out of timeseries.csv and counted (steps_missing), never guessed.
// The rows come from hil-run's recorder (hil::recorder::Recorder), so they are assembled exactly as
// hil-sim's and hil-run's.
#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/fmt/fmt.h>
#include <nlohmann/json.hpp>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/framework/node.hpp"
#include "hil/monitor/commands.hpp"
#include "hil/monitor/mcap_writer.hpp"
#include "hil/monitor/record_schemas.hpp"
#include "hil/recorder/recorder.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::monitor {
namespace {

namespace fs = std::filesystem;
namespace hdds = common::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr const char* kMcapName = "recording.mcap";
// How long the barrier recorder waits between creating its readers and saying READY.
constexpr std::chrono::milliseconds kAnnouncementSettle{500};
// What a recording writes into DIR (and, with --force, replaces).
constexpr const char* kOutputs[] = {"scenario.toml", "timeseries.csv", "metrics.json", kMcapName};

struct RecordOptions {
  std::string out;
  bool barrier = false;
  std::string name = "monitor";
  double duration_s = 0;
  double wait_s = 15;
  bool force = false;
};

std::uint64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

// Per-step topics whose sample of step k must be written before k is acknowledged, besides the
// recorder's own three (state, output, diagnostics).
enum Gate : unsigned { kGateTick = 0, kGateCommand, kGateReference, kGateCount };

// The MCAP side of the recording: one channel per topic, thread-safe (the DDS listener threads of
// all readers write into it).
class Recording {
 public:
  explicit Recording(const std::string& path) : writer_(path, options()) {}

  // Registers a topic: its schema (once per type) and its channel. Before any write.
  template <class PubSubType>
  std::size_t add_topic(const std::string& topic, const std::string& type, bool reliable) {
    std::uint16_t schema = 0;
    for (const auto& channel : channels_) {
      if (channel->type == type) schema = channel->schema_id;
    }
    if (schema == 0) schema = writer_.add_schema(type, "omgidl", idl_schema(type));
    auto channel = std::make_unique<Channel>();
    channel->topic = topic;
    channel->type = type;
    channel->schema_id = schema;
    channel->type_support = std::make_unique<PubSubType>();
    channel->id = writer_.add_channel(
        schema, topic, "cdr",
        {{"dds_type", type}, {"reliability", reliable ? "reliable" : "best_effort"}});
    channels_.push_back(std::move(channel));
    return channels_.size() - 1;
  }

  void add_metadata(const std::string& name, const std::map<std::string, std::string>& values) {
    std::lock_guard<std::mutex> lock(mutex_);
    writer_.add_metadata(name, values);
  }

  // Serializes the sample with its type's PubSubType (the CDR bytes with their encapsulation
  // header, as a DDS writer puts them on the wire) and writes it. False if the recording is closed
  // or failed (the first error is kept).
  bool write(std::size_t index, const void* sample, const hdds::SampleInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (writer_.closed() || !error_.empty()) return false;
    Channel& channel = *channels_[index];
    try {
      auto* type = channel.type_support.get();
      const std::uint32_t size = type->getSerializedSizeProvider(const_cast<void*>(sample))();
      if (channel.payload.max_size < size) channel.payload.reserve(size);
      channel.payload.length = 0;
      if (!type->serialize(const_cast<void*>(sample), &channel.payload)) {
        throw std::runtime_error("cannot serialize a " + channel.type + " sample of " +
                                 channel.topic);
      }
      const std::int64_t source_ns = info.source_timestamp.to_ns();
      writer_.write_message(
          channel.id, static_cast<std::uint32_t>(info.sample_identity.sequence_number().low),
          realtime_ns(), source_ns > 0 ? static_cast<std::uint64_t>(source_ns) : 0,
          channel.payload.data, channel.payload.length);
      return true;
    } catch (const std::exception& e) {
      error_ = e.what();
      return false;
    }
  }

  // Closes the file properly (summary, footer). Idempotent; later writes are ignored.
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (writer_.closed()) return;
    try {
      writer_.close();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
  }

  std::string error() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
  }
  nlohmann::json samples_per_topic() const {
    std::lock_guard<std::mutex> lock(mutex_);
    nlohmann::json out = nlohmann::json::object();
    for (const auto& channel : channels_) {
      out[channel->topic] = writer_.channel_message_count(channel->id);
    }
    return out;
  }
  std::uint64_t messages() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return writer_.message_count();
  }
  std::uint64_t chunks() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return writer_.chunk_count();
  }

 private:
  static mcap::WriterOptions options() {
    mcap::WriterOptions o;
    o.library = "hil-monitor record";
    return o;
  }
  struct Channel {
    std::string topic, type;
    std::uint16_t id = 0, schema_id = 0;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type_support;
    SerializedPayload_t payload;
  };
  mutable std::mutex mutex_;
  mcap::Writer writer_;
  std::vector<std::unique_ptr<Channel>> channels_;
  std::string error_;
};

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

// One recording, in the stages run_record runs in order (docs/monitor-record.md). A stage that
// ends the recording returns its exit status, having undone what it must in the order the run
// needs; one that lets the recording go on returns nothing. The members are declared in teardown
// order reversed: the readers go first, then the participant (so no callback runs into what
// follows), the recorder, and last the MCAP recording.
class RecordSession {
 public:
  RecordSession(const common::NodeOptions& cli, const RecordOptions& ro);

  std::optional<int> open_output();
  std::optional<int> join_run();
  std::optional<int> wait_for_peers();
  std::optional<int> open_recording();
  void add_channels();
  std::optional<int> create_recorder();
  void create_readers();
  void wait_for_writers();
  void record();
  void drain();
  int finish();
  void close();

 private:
  // The MCAP channel of each topic, in the order of docs/topics.md.
  struct Channels {
    std::size_t tick = 0, control = 0, config = 0, ack = 0, state = 0, command = 0, output = 0,
                reference = 0, diagnostics = 0, status = 0;
  };
  template <class T, class PubSubType>
  using Reader = hdds::Reader<T, PubSubType>;

  void forget_folder();
  int refuse(int status);
  hdds::QosPreset qos(hdds::QosPreset preset) const;
  bool write_sample(std::size_t channel, const void* sample, const hdds::SampleInfo& info);
  void on_write_error();
  auto tap(std::size_t channel, int gate);
  auto untimed(std::size_t channel);
  std::string end_reason() const;
  nlohmann::json metrics(const std::string& end_reason, std::uint64_t missing) const;

  const RecordOptions& ro_;
  common::NodeOptions node_options_;
  common::NodeTiming timing_;
  const bool reliable_;
  const std::string mcap_path_;
  const std::string mcap_part_;
  bool created_ = false;  // DIR is new: removed again if the recording never starts
  std::shared_ptr<spdlog::logger> log_;
  std::int64_t found_ns_ = 0;  // --duration-s counts from here
  hil::RunConfig config_;
  common::Scenario scenario_;
  Channels channels_;
  // Step k of the gated topics written (-1: none yet): the condition for acknowledging k.
  std::array<std::atomic<std::int64_t>, kGateCount> written_{};
  std::atomic<recorder::Recorder*> poll_target_{nullptr};
  std::atomic<bool> failed_{false};
  std::atomic<bool> done_{false};
  std::atomic<bool> duration_reached_{false};
  int status_ = common::kExitOk;
  std::string error_;

  std::unique_ptr<Recording> recording_;
  std::unique_ptr<recorder::Recorder> recorder_;
  std::unique_ptr<common::NodeRuntime> runtime_;
  Reader<hil::ClockTick, hil::ClockTickPubSubType> tick_reader_;
  Reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType> command_reader_;
  Reader<hil::Reference, hil::ReferencePubSubType> reference_reader_;
  Reader<hil::ClockTick, hil::ClockTickPubSubType> control_reader_;
  Reader<hil::StepAck, hil::StepAckPubSubType> ack_reader_;
  Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
  Reader<hil::RunConfig, hil::RunConfigPubSubType> config_reader_;
};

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

hdds::QosPreset RecordSession::qos(hdds::QosPreset preset) const {
  preset.reliable = reliable_;
  return preset;
}

// Writes a sample into its channel; a write error fails the run (once). False if the sample was
// not written.
bool RecordSession::write_sample(std::size_t channel, const void* sample,
                                 const hdds::SampleInfo& info) {
  if (recording_->write(channel, sample, info)) return true;
  if (!recording_->error().empty()) on_write_error();
  return false;
}

void RecordSession::on_write_error() {
  if (!failed_.exchange(true)) {
    runtime_->fail("cannot write " + mcap_part_ + ": " + recording_->error());
  }
}

// A gated topic's sample of this run marks its step written, then lets the recorder complete the
// steps that waited for it.
auto RecordSession::tap(std::size_t channel, int gate) {
  return [this, channel, gate](const auto& sample, const hdds::SampleInfo& info) {
    if (!write_sample(channel, &sample, info)) return;
    if (gate < 0 || sample.stamp().run_id() != config_.run_id()) return;
    auto& w = written_[static_cast<std::size_t>(gate)];
    const auto step = static_cast<std::int64_t>(sample.stamp().step());
    if (step > w.load()) w.store(step);
    if (auto* r = poll_target_.load()) r->poll();
  };
}

auto RecordSession::untimed(std::size_t channel) {
  return [this, channel](const auto& sample, const hdds::SampleInfo& info) {
    write_sample(channel, &sample, info);
  };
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

// The channels, in the order of docs/topics.md, and the run's metadata.
void RecordSession::add_channels() {
  namespace topics = common::topics;
  Recording& r = *recording_;
  channels_.tick =
      r.add_topic<hil::ClockTickPubSubType>(topics::kTick, "hil::ClockTick", reliable_);
  channels_.control =
      r.add_topic<hil::ClockTickPubSubType>(topics::kControl, "hil::ClockTick", reliable_);
  channels_.config =
      r.add_topic<hil::RunConfigPubSubType>(topics::kRunConfig, "hil::RunConfig", true);
  channels_.ack = r.add_topic<hil::StepAckPubSubType>(topics::kAck, "hil::StepAck", reliable_);
  channels_.state =
      r.add_topic<hil::PlantStatePubSubType>(topics::kPlantState, "hil::PlantState", reliable_);
  channels_.command = r.add_topic<hil::ActuatorCommandPubSubType>(
      topics::kActuatorCommand, "hil::ActuatorCommand", reliable_);
  channels_.output = r.add_topic<hil::ActuatorOutputPubSubType>(topics::kActuatorOutput,
                                                                "hil::ActuatorOutput", reliable_);
  channels_.reference =
      r.add_topic<hil::ReferencePubSubType>(topics::kReference, "hil::Reference", reliable_);
  channels_.diagnostics = r.add_topic<hil::ControllerDiagnosticsPubSubType>(
      topics::kDiagnostics, "hil::ControllerDiagnostics", reliable_);
  channels_.status = r.add_topic<hil::ParticipantStatusPubSubType>(
      topics::kStatus, "hil::ParticipantStatus", reliable_);
  r.add_metadata("hil.run", {{"run_id", fmt::format("{:016x}", config_.run_id())},
                             {"scenario_name", config_.scenario_name().to_string()},
                             {"scenario_digest", config_.scenario_digest().to_string()},
                             {"dt_ns", std::to_string(config_.dt_ns())},
                             {"steps", std::to_string(config_.steps())},
                             {"clock_mode",
                              config_.mode() == hil::CLOCK_MODE_REALTIME ? "realtime" : "lockstep"},
                             {"domain_id", std::to_string(node_options_.common.domain_id)},
                             {"recorder", ro_.name},
                             {"barrier", ro_.barrier ? "true" : "false"}});
}

// hil-run's recorder, writing the three topics it reads into the MCAP file as they come; in the
// barrier it acknowledges step k only once the gated topics' samples of k are written too.
std::optional<int> RecordSession::create_recorder() {
  recorder::RecorderOptions options;
  options.reliable = reliable_;
  options.on_state = [this](const hil::PlantState& s, const hdds::SampleInfo& info) {
    write_sample(channels_.state, &s, info);
  };
  options.on_output = [this](const hil::ActuatorOutput& s, const hdds::SampleInfo& info) {
    write_sample(channels_.output, &s, info);
  };
  options.on_diagnostics = [this](const hil::ControllerDiagnostics& s,
                                  const hdds::SampleInfo& info) {
    write_sample(channels_.diagnostics, &s, info);
  };
  if (ro_.barrier) {
    options.step_ready = [this](std::uint64_t step) {
      for (const auto& w : written_) {
        if (w.load() < static_cast<std::int64_t>(step)) return false;
      }
      return true;
    };
  }
  try {
    recorder_ = std::make_unique<recorder::Recorder>(*runtime_, scenario_, ro_.out, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-monitor record: %s\n", e.what());
    recording_->close();
    runtime_.reset();
    return common::kExitFailure;
  }
  poll_target_.store(recorder_.get());
  return std::nullopt;
}

// The other topics' readers.
void RecordSession::create_readers() {
  namespace topics = common::topics;
  auto& participant = runtime_->participant();
  const auto depth = common::kRealtimeDataDepth;
  tick_reader_ = participant.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      topics::kTick, qos(hdds::per_step_qos(depth)), tap(channels_.tick, kGateTick));
  command_reader_ = participant.make_reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
      topics::kActuatorCommand, qos(hdds::per_step_qos(depth)),
      tap(channels_.command, kGateCommand));
  reference_reader_ = participant.make_reader<hil::Reference, hil::ReferencePubSubType>(
      topics::kReference, qos(hdds::per_step_qos(depth)), tap(channels_.reference, kGateReference));
  control_reader_ = participant.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      topics::kControl, qos(hdds::per_step_qos(64)), untimed(channels_.control));
  ack_reader_ = participant.make_reader<hil::StepAck, hil::StepAckPubSubType>(
      topics::kAck, qos(hdds::per_step_qos(depth)), untimed(channels_.ack));
  // Our own status is left out: it reaches this reader in our heartbeat thread (intra-process
  // delivery), which must never wait for the recording (a slow disk would stop our heartbeat, and
  // the clock would declare us lost).
  const auto own_prefix = participant.native()->guid().guidPrefix;
  status_reader_ =
      participant.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
          topics::kStatus, qos(hdds::status_qos(64)),
          [this, own_prefix](const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
            if (info.sample_identity.writer_guid().guidPrefix == own_prefix) return;
            write_sample(channels_.status, &s, info);
          });
  config_reader_ = participant.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
      topics::kRunConfig, hdds::durable_qos(), untimed(channels_.config));
}

// In the barrier, the gated readers must be matched before READY (Recorder::run), or the first
// samples would never reach them and step 0 would wait for ever. Sets the status and error the
// recording ends with if they are not.
void RecordSession::wait_for_writers() {
  if (!ro_.barrier) return;
  namespace topics = common::topics;
  struct Wait {
    const char* topic;
    std::function<bool(std::chrono::milliseconds)> matched;
  };
  const Wait waits[] = {
      {topics::kTick, [&](auto t) { return tick_reader_.wait_for_matched(1, t); }},
      {topics::kActuatorCommand, [&](auto t) { return command_reader_.wait_for_matched(1, t); }},
      {topics::kReference, [&](auto t) { return reference_reader_.wait_for_matched(1, t); }},
  };
  const auto deadline = std::chrono::steady_clock::now() + timing_.match_timeout;
  for (const auto& wait : waits) {
    while (!wait.matched(std::chrono::milliseconds(50))) {
      if (common::Shutdown::requested() || runtime_->ended() ||
          std::chrono::steady_clock::now() >= deadline) {
        error_ = "no writer of " + std::string(wait.topic) + " within " +
                 fmt::format("{:g}", timing_.match_timeout.count() / 1000.0) + " s";
        status_ = common::Shutdown::requested() ? common::kExitInterrupted : common::kExitFailure;
        break;
      }
    }
    if (!error_.empty()) break;
  }
  if (!error_.empty() && !common::Shutdown::requested()) runtime_->fail("record: " + error_);
  // Our readers are matched on our side at once (the writers were discovered long ago), but a
  // writer delivers only to readers it has matched itself, once our endpoint announcement has
  // reached and been processed by its participant; a sample of step 0 sent before that is lost
  // and the barrier stalls (seen once under load: "no acknowledgement from monitor"). Fast DDS
  // shows that match only on the writer's side, so the recorder gives the announcements time
  // before READY. A stopgap: the nodes should wait for every reader the run expects (report).
  if (error_.empty()) common::Shutdown::wait_for(kAnnouncementSettle);
}

// The recording proper: the recorder's whole life in a worker thread, while this thread stops at
// --duration-s and flushes the time series once a second so the file grows visibly.
void RecordSession::record() {
  if (!error_.empty()) return;
  std::thread worker([this] {
    status_ = recorder_->run(error_);
    done_.store(true);
  });
  auto next_flush = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (!done_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (ro_.duration_s > 0 && !duration_reached_.load() &&
        static_cast<double>(common::monotonic_ns() - found_ns_) * 1e-9 >= ro_.duration_s) {
      duration_reached_.store(true);
      common::Shutdown::request(0);  // ends wait_for_end like a signal; told apart in finish()
    }
    if (std::chrono::steady_clock::now() >= next_flush) {
      recorder_->flush();
      next_flush += std::chrono::seconds(1);
    }
  }
  worker.join();
}

// Outside the barrier, the last step's samples may still be on their way when TICK_STOP comes:
// wait (bounded) until every step is resolved or nothing came for 200 ms.
void RecordSession::drain() {
  if (ro_.barrier || status_ != common::kExitOk || duration_reached_.load()) return;
  const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  std::uint64_t seen = recorder_->next_step();
  auto quiet_since = std::chrono::steady_clock::now();
  while (recorder_->next_step() < recorder_->steps_expected() &&
         std::chrono::steady_clock::now() < limit &&
         std::chrono::steady_clock::now() - quiet_since < std::chrono::milliseconds(200)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (recorder_->next_step() != seen) {
      seen = recorder_->next_step();
      quiet_since = std::chrono::steady_clock::now();
    }
  }
}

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

int run_record(const common::NodeOptions& cli, const RecordOptions& ro) {
  RecordSession session(cli, ro);
  if (auto exit = session.open_output()) return *exit;
  if (auto exit = session.join_run()) return *exit;
  if (auto exit = session.wait_for_peers()) return *exit;
  if (auto exit = session.open_recording()) return *exit;
  session.add_channels();
  if (auto exit = session.create_recorder()) return *exit;
  session.create_readers();
  session.wait_for_writers();
  session.record();
  session.drain();
  const int exit_status = session.finish();
  common::exit_if_teardown_hangs(exit_status);
  session.close();
  return exit_status;
}

}  // namespace

Command add_record_command(CLI::App& app, const common::NodeOptions& options) {
  auto ro = std::make_shared<RecordOptions>();
  Command command;
  auto* sub = app.add_subcommand(
      "record",
      "record a live run: a run folder in hil-sim's format and an MCAP file with the IDL schemas "
      "(docs/monitor-record.md)");
  sub->add_option("--out,-o", ro->out, "run folder to write (created; must be empty or new)")
      ->required();
  sub->add_flag("--barrier", ro->barrier,
                "take part in the lockstep barrier (start the run with hil-run --expect NAME): "
                "nothing is lost; otherwise best effort, and missing steps are counted");
  sub->add_option("--name", ro->name, "participant name in the barrier")
      ->check([](const std::string& name) -> std::string {
        if (name.empty() || name.size() > 31) return "a participant name has 1 to 31 characters";
        return "";
      })
      ->capture_default_str();
  add_bounded_option(sub, "--duration-s", ro->duration_s,
                     "stop after this long (0 = at the end of the run); in the barrier, leaving "
                     "early ends the run",
                     0.0, 1e7, ShowDefault::kNo);
  add_bounded_option(sub, "--wait-s", ro->wait_s, "how long to wait for a run (its configuration)",
                     0.1, 3600.0);
  sub->add_flag("--force", ro->force, "record into an existing non-empty folder");
  command.subcommand = sub;
  command.run = [&options, ro] { return run_record(options, *ro); };
  return command;
}

}  // namespace hil::monitor
