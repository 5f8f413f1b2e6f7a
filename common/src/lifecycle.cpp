#include "hil/common/lifecycle.hpp"

#include "hil/common/enum_names.hpp"

namespace hil::common {

namespace {
// By the IDL's integer value of each state, which is also LifecyclePhase's.
constexpr const char* kStateNames[] = {"STARTING", "READY",    "RUNNING",
                                       "PAUSED",   "FINISHED", "ERROR"};
static_assert(static_cast<int>(LifecyclePhase::kStarting) == 0 &&
                  static_cast<int>(LifecyclePhase::kReady) == 1 &&
                  static_cast<int>(LifecyclePhase::kRunning) == 2 &&
                  static_cast<int>(LifecyclePhase::kPaused) == 3 &&
                  static_cast<int>(LifecyclePhase::kFinished) == 4 &&
                  static_cast<int>(LifecyclePhase::kError) == 5,
              "LifecyclePhase follows the IDL's LifecycleState order");
}  // namespace

const char* lifecycle_state_name(long value, const char* unknown) {
  constexpr long kCount = static_cast<long>(sizeof kStateNames / sizeof kStateNames[0]);
  return value >= 0 && value < kCount ? kStateNames[value] : unknown;
}

const char* to_string(LifecyclePhase phase) {
  return lifecycle_state_name(static_cast<long>(phase));
}

const char* to_string(LifecycleEvent event) {
  static constexpr EnumName<LifecycleEvent> kNames[] = {
      {LifecycleEvent::kConfigured, "configured"}, {LifecycleEvent::kPeersMatched, "peers matched"},
      {LifecycleEvent::kStarted, "tick 0"},        {LifecycleEvent::kPaused, "pause"},
      {LifecycleEvent::kResumed, "resume"},        {LifecycleEvent::kStopped, "stop"},
      {LifecycleEvent::kFailed, "failure"}};
  return name_of(event, kNames, "?");
}

Lifecycle::Transition Lifecycle::apply(LifecycleEvent event) {
  const LifecyclePhase from = phase_;
  auto result = [&](bool legal) { return Transition{from, phase_, legal}; };
  if (ended()) return result(false);  // FINISHED and ERROR are final
  switch (event) {
    case LifecycleEvent::kConfigured:
      if (configured_) return result(false);
      configured_ = true;
      return result(true);
    case LifecycleEvent::kPeersMatched:
      if (!configured_ || peers_matched_) return result(false);
      peers_matched_ = true;
      if (phase_ == LifecyclePhase::kStarting && !started_) phase_ = LifecyclePhase::kReady;
      return result(true);
    case LifecycleEvent::kStarted:
      // Only the first tick 0 of a configured run; a READY that comes later changes nothing.
      if (!configured_ || started_) return result(false);
      started_ = true;
      phase_ = LifecyclePhase::kRunning;
      return result(true);
    case LifecycleEvent::kPaused:
      if (phase_ != LifecyclePhase::kRunning) return result(false);
      phase_ = LifecyclePhase::kPaused;
      return result(true);
    case LifecycleEvent::kResumed:
      if (phase_ != LifecyclePhase::kPaused) return result(false);
      phase_ = LifecyclePhase::kRunning;
      return result(true);
    case LifecycleEvent::kStopped:
      phase_ = LifecyclePhase::kFinished;
      return result(true);
    case LifecycleEvent::kFailed:
      phase_ = LifecyclePhase::kError;
      return result(true);
  }
  return result(false);
}

}  // namespace hil::common
