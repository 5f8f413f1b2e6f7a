#include "hil/common/protocol/step_schedule.hpp"

#include "hil/common/enum_names.hpp"
#include "hil/common/names.hpp"

namespace hil::common::protocol {

const char* to_string(StepMode mode) {
  static constexpr EnumName<StepMode> kNames[] = {{StepMode::kOnInput, "on input"},
                                                  {StepMode::kJoin, "join"},
                                                  {StepMode::kQueueAhead, "queue ahead"},
                                                  {StepMode::kLatest, "latest sample"},
                                                  {StepMode::kOwnClock, "own clock"}};
  return name_of(mode, kNames, "?");
}

StepMode step_mode(const std::function<bool(const std::string&)>& free_running,
                   const std::string& self, const std::string& producer, bool joins_ticks) {
  if (free_running(self)) return StepMode::kOwnClock;
  if (free_running(producer)) return StepMode::kLatest;
  if (!joins_ticks) return StepMode::kOnInput;
  // The producer is in the barrier; if its own input comes from a rig, it steps on the ticks with
  // that rig's latest sample (kLatest) and can publish step k+1 before this participant computed k.
  if (free_running(names::producer_of(producer))) return StepMode::kQueueAhead;
  return StepMode::kJoin;
}

}  // namespace hil::common::protocol
