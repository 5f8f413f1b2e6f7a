// The loop as a read-only observer sees it: best-effort, non-data-sharing readers of the three
// per-step topics that make a step (PlantState, ControllerDiagnostics, ActuatorOutput), joined by
// step into LoopSamples, plus every participant's latest ParticipantStatus and the run
// configuration. It never writes and is not in the barrier: the loop never waits for it; a step
// whose three samples do not all arrive is dropped (counted), never guessed.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/common/dds/participant.hpp"
#include "hil/monitor/loop_metrics.hpp"

namespace hil::monitor {

class LoopTap {
 public:
  // Called on a DDS listener thread, once per joined step, in increasing step order, with the
  // tap's join lock held: keep it short (copy the sample), and do not call the tap from it. For
  // the same reason, never call a tap method while holding a lock that `on_step` takes (a poller
  // that did so deadlocked against the listener thread).
  using OnStep = std::function<void(const LoopSample&)>;

  // Creates the readers on `participant` at once. `on_step` may be empty.
  LoopTap(common::dds::Participant& participant, OnStep on_step);
  ~LoopTap();
  LoopTap(const LoopTap&) = delete;
  LoopTap& operator=(const LoopTap&) = delete;

  // Latest status of every participant seen, by name.
  std::map<std::string, hil::ParticipantStatus> participants() const;
  // The run configuration, once one was seen (the newest run's).
  std::optional<hil::RunConfig> run_config() const;
  // The newest sample of each of the three topics, whether or not its step joined (a free-running
  // rig's samples never join the others'): step and t are the diagnostics'. `parts` says which
  // topics have delivered (bit 0 state, 1 diagnostics, 2 output).
  LoopSample latest(unsigned* parts = nullptr) const;
  std::uint64_t steps_joined() const;
  std::uint64_t steps_dropped() const;  // incomplete, given up

 private:
  // The participant owns the DDS readers and keeps them (and their callbacks) until it is itself
  // deleted, which may be after this tap: the callbacks hold this state by shared_ptr, and once
  // the tap is gone (`closed`) they do nothing.
  struct State;
  std::shared_ptr<State> state_;

  common::dds::Reader<hil::PlantState, hil::PlantStatePubSubType> state_reader_;
  common::dds::Reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>
      diagnostics_reader_;
  common::dds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType> output_reader_;
  common::dds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType> status_reader_;
  common::dds::Reader<hil::RunConfig, hil::RunConfigPubSubType> config_reader_;
};

}  // namespace hil::monitor
