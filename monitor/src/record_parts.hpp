// The parts of hil-monitor record (record.cpp runs them; internal to hil-monitor): its options, the
// MCAP side of a recording (Recording: record_mcap.cpp), and one recording in stages
// (RecordSession: record_join.cpp up to the run joined, record_capture.cpp the recording proper,
// record_finish.cpp its end).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/framework/node.hpp"
#include "hil/monitor/mcap_writer.hpp"
#include "hil/monitor/record_schemas.hpp"
#include "hil/recorder/recorder.hpp"

namespace hil::monitor {

namespace hdds = common::dds;

constexpr const char* kMcapName = "recording.mcap";

struct RecordOptions {
  std::string out;
  bool barrier = false;
  std::string name = "monitor";
  double duration_s = 0;
  double wait_s = 15;
  bool force = false;
};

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
  bool write(std::size_t index, const void* sample, const hdds::SampleInfo& info);

  // Closes the file properly (summary, footer). Idempotent; later writes are ignored.
  void close();

  std::string error() const;
  nlohmann::json samples_per_topic() const;
  std::uint64_t messages() const;
  std::uint64_t chunks() const;

 private:
  static mcap::WriterOptions options();
  struct Channel {
    std::string topic, type;
    std::uint16_t id = 0, schema_id = 0;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type_support;
    eprosima::fastrtps::rtps::SerializedPayload_t payload;
  };
  mutable std::mutex mutex_;
  mcap::Writer writer_;
  std::vector<std::unique_ptr<Channel>> channels_;
  std::string error_;
};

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

}  // namespace hil::monitor
