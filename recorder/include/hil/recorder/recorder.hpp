// The recorder of a distributed run: participant "recorder" in the lockstep barrier. It subscribes
// three per-step topics (PlantState, ActuatorOutput, ControllerDiagnostics: the last carries u and
// gamma_d), assembles one StepRecord per step exactly as the in-process runner does
// (sim/src/in_process_runner.cpp), streams it to timeseries.csv and the metrics, and acknowledges
// the step only after its row is written. It also follows every participant's status (for the
// launcher's "waiting for ..." and error messages).
// hil-monitor record uses it too (RecorderOptions): in the barrier under its own name, or as a
// best-effort observer outside it that leaves out the steps whose samples did not all arrive.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <fastdds/rtps/common/InstanceHandle.h>

#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/framework/node.hpp"
#include "hil/recorder/peer_status.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::recorder {

// Reader depth of the recorder's per-step readers. Lockstep bounds what is in flight per topic: the
// recorder acknowledges step k only when it holds all three samples of k, and the clock ticks k + 1
// only after that, so at most two samples per topic are unread at a time (PlantState k + 1 leaves
// the plant with its ack of k). In real time the ticks do not wait, and after a stall the recorder
// may hold many steps: the depth is the writers' real-time depth (common::kRealtimeDataDepth). The
// listener takes every sample as it arrives, so the depth costs nothing in lockstep.
inline constexpr std::int32_t kRecorderReaderDepth = common::kRealtimeDataDepth;

// How a recorder other than hil-run's reads (hil-monitor record). The defaults are hil-run's.
struct RecorderOptions {
  // Reliable readers: the recorder is in the barrier, no step is lost. False: best-effort readers
  // (an observer outside the barrier, which a reliable reader could stall, docs/monitor.md); a step
  // whose sample was lost is left out (steps_missing()) once every topic that lacks it delivered a
  // later step: a reader gets each writer's samples in order, so the lost one will not come.
  bool reliable = true;
  // Called in the listener thread with every valid sample of the three topics, as received (before
  // any check), and before the sample can complete its step (so before its step is acknowledged).
  std::function<void(const hil::PlantState&, const common::dds::SampleInfo&)> on_state;
  std::function<void(const hil::ActuatorOutput&, const common::dds::SampleInfo&)> on_output;
  std::function<void(const hil::ControllerDiagnostics&, const common::dds::SampleInfo&)>
      on_diagnostics;
  // An extra condition for writing and acknowledging step k (the caller holds other topics' samples
  // of k); called with the recorder's lock held, so it must not call back into the recorder. Call
  // poll() when it may have become true.
  std::function<bool(std::uint64_t step)> step_ready;
};

class Recorder {
 public:
  // Creates the readers on the runtime's participant at once (so matching runs while the other
  // processes start) and opens `run_dir`/timeseries.csv.
  Recorder(common::NodeRuntime& runtime, const common::Scenario& scenario,
           const std::string& run_dir, RecorderOptions options = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // The participant's whole life: accept the run configuration (unless the runtime accepted one
  // already), wait for the writers of the three topics (NodeRuntime::wait_for_peers: as long as
  // the clock waits, bounded by the runtime's match timeout), READY, record, until the run
  // ends. Returns the runtime's exit status (0 finished, 1 failed, 2 refused, 130 interrupted);
  // `error` says why when not 0.
  int run(std::string& error);

  // Writes every step that became complete (RecorderOptions::step_ready changed).
  void poll();

  std::uint64_t steps_recorded() const { return recorded_.load(); }
  // Best-effort readers only: steps left out because a sample of theirs was lost (or came before
  // the recorder joined); the steps still pending at the end are not counted here.
  std::uint64_t steps_missing() const { return missing_.load(); }
  // The next step a row is expected for (recorded + missing).
  std::uint64_t next_step() const { return next_step_.load(); }
  std::uint64_t steps_expected() const { return steps_; }
  std::uint64_t rejected() const { return runtime_.rejected(); }
  bool complete() const { return recorded_.load() >= steps_; }
  std::int64_t tick0_ns() const { return tick0_ns_.load(); }  // 0 if no tick yet
  std::int64_t last_step_ns() const {
    return last_step_ns_.load();
  }  // when the last row was written
  std::uint64_t last_tick() const { return last_tick_.load(); }

  // Flushes the time series (the main thread calls it periodically, so the file grows visibly).
  void flush();
  // Flushes and closes the time series; no step is recorded after this.
  void close();

  std::map<std::string, PeerStatus> peers() const;
  // What the next step's row still waits for ("step 422: has PlantState, lacks ActuatorOutput,
  // ..."), or "" when nothing is pending: for the error message of a run that stalled.
  std::string describe_pending() const;
  const common::MetricsAccumulator& metrics() const { return metrics_; }

 private:
  enum Topic : unsigned { kState = 0, kOutput, kDiagnostics, kTopicCount };
  // Steps held at once: lockstep needs 2. In real time the loop does not wait for the recorder: a
  // sample repaired late (a lost datagram, resent after the writer's next heartbeat) holds the
  // recorder's row while the loop goes on, and every later sample must still find a slot. 2048
  // steps (2 s at 1 kHz, the step timeout) of about 0.5 KB each.
  static constexpr std::uint64_t kWindow = 2048;
  struct Slot {
    std::uint64_t step = ~0ull;
    unsigned mask = 0;
    hil::PlantState state;
    hil::ActuatorOutput output;
    hil::ControllerDiagnostics diagnostics;
  };

  // Checks run, writer and step; returns the slot to fill or nullptr (the sample is rejected). The
  // sample of a free-running rig's topic goes to latest_ instead (the returned slot).
  Slot* admit(Topic topic, const hil::StepStamp& stamp, const common::dds::SampleInfo& info);
  void complete_steps();         // with mutex_ held: records, then acknowledges
  void record_complete_steps();  // with mutex_ held
  // Best-effort readers: gives up every step before `step` (with mutex_ held).
  void skip_to(std::uint64_t step);
  void on_status(const hil::ParticipantStatus& status);

  common::NodeRuntime& runtime_;
  const RecorderOptions options_;
  const common::Scenario scenario_;
  const std::int64_t dt_ns_;
  const std::uint64_t steps_;

  mutable std::mutex mutex_;
  std::unique_ptr<common::TimeSeriesWriter> series_;
  common::MetricsAccumulator metrics_;
  common::StepRecord record_;
  std::array<Slot, kWindow> slots_;
  // Real time with free-running rigs: their topics are used as the latest sample, not by step.
  std::array<bool, kTopicCount> rig_topic_{};
  Slot latest_;  // latest_.mask: which rig topics have a sample
  std::atomic<std::uint64_t> next_step_{0};
  std::atomic<std::uint64_t> recorded_{0};
  std::atomic<std::uint64_t> missing_{0};
  // Best-effort readers: the latest step each topic delivered (-1: none yet).
  std::array<std::int64_t, kTopicCount> latest_step_{-1, -1, -1};
  // Lockstep with a grant window (mutex_): the plant does not acknowledge, so this recorder's ack
  // of k waits for state k + 1 (the plant finished k). The highest state step of this run's plant
  // seen (the one after the last step included), and the last step acknowledged.
  bool await_plant_ = false;
  std::int64_t state_through_ = -1;
  std::int64_t acked_through_ = -1;
  std::int64_t last_write_ns_ = 0;  // how long writing the last row took (the ack's compute_ns)
  std::atomic<std::int64_t> tick0_ns_{0};
  std::atomic<std::int64_t> last_step_ns_{0};
  std::atomic<std::uint64_t> last_tick_{0};
  std::string write_error_;

  mutable std::mutex peers_mutex_;
  std::map<std::string, PeerStatus> peers_;

  common::dds::Reader<hil::PlantState, hil::PlantStatePubSubType> state_reader_;
  common::dds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_reader_;
  common::dds::Reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>
      diagnostics_reader_;
  common::dds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
};

}  // namespace hil::recorder
