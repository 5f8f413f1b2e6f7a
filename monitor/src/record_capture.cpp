// hil-monitor record's recording proper: the MCAP channels, hil-run's recorder and the other
// topics' readers writing into them, the wait for the barrier's writers, the recording loop and,
// outside the barrier, the drain of the last samples.
#include <chrono>
#include <cstdio>
#include <functional>
#include <thread>

#include <spdlog/fmt/fmt.h>

#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "record_parts.hpp"

namespace hil::monitor {
namespace {

// How long the barrier recorder waits between creating its readers and saying READY.
constexpr std::chrono::milliseconds kAnnouncementSettle{500};

}  // namespace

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

}  // namespace hil::monitor
