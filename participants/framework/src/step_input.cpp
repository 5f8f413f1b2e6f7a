#include "hil/framework/step_input.hpp"

namespace hil::common {

const char* to_string(StepMode mode) {
  switch (mode) {
    case StepMode::kOnInput:
      return "on input";
    case StepMode::kJoin:
      return "join";
    case StepMode::kQueueAhead:
      return "queue ahead";
    case StepMode::kLatest:
      return "latest sample";
    case StepMode::kOwnClock:
      return "own clock";
  }
  return "?";
}

StepMode step_mode(const NodeRuntime& runtime, const std::string& self, const std::string& producer,
                   bool joins_ticks) {
  if (runtime.free_running(self)) return StepMode::kOwnClock;
  if (runtime.free_running(producer)) return StepMode::kLatest;
  if (!joins_ticks) return StepMode::kOnInput;
  // The producer is in the barrier; if its own input comes from a rig, it steps on the ticks with
  // that rig's latest sample (kLatest) and can publish step k+1 before this node computed k.
  if (runtime.free_running(names::producer_of(producer))) return StepMode::kQueueAhead;
  return StepMode::kJoin;
}

}  // namespace hil::common
