// What a participant's ParticipantStatus heartbeats tell the rest of a run: the recorder keeps one
// PeerStatus a participant, and hil-run's progress, outcome and metrics read them. A header of its
// own (the generated types only), so that the launcher's library reads peers without linking the
// recorder or the node runtime.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "hil/ParticipantStatus.h"

namespace hil::recorder {

// What the recorder knows about another participant from its ParticipantStatus.
struct PeerStatus {
  hil::LifecycleState state = hil::STATE_STARTING;
  std::uint64_t run_id = 0;
  std::uint64_t last_step = 0;
  std::uint64_t rejected = 0;
  std::map<std::string, std::uint64_t> rejected_by_reason;  // ParticipantStatus.rejected_by_reason
  std::uint32_t foreign_writers = 0;
  std::uint64_t incompatible_qos = 0;
  std::int32_t pid = 0;
  std::string host;
  std::string message;
  std::int64_t seen_ns = 0;  // launcher's monotonic ns of the last heartbeat
  // Real-time mode: the participant's own timing, as of its last status.
  hil::ParticipationMode mode = hil::MODE_LOCKSTEP;
  std::uint64_t overruns = 0;
  hil::TimingSummary compute, tick_jitter, state_to_delta, input_age;
  std::map<std::string, std::uint64_t> overruns_by_participant;  // the clock's
  std::uint64_t stale_inputs = 0;     // a consumer of a rig: steps on a stale sample
  std::int64_t input_max_age_ns = 0;  // its limit
};

}  // namespace hil::recorder
