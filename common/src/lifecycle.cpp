#include "hil/common/lifecycle.hpp"

namespace hil::common {

const char* to_string(LifecyclePhase phase) {
  switch (phase) {
    case LifecyclePhase::kStarting:
      return "STARTING";
    case LifecyclePhase::kReady:
      return "READY";
    case LifecyclePhase::kRunning:
      return "RUNNING";
    case LifecyclePhase::kPaused:
      return "PAUSED";
    case LifecyclePhase::kFinished:
      return "FINISHED";
    case LifecyclePhase::kError:
      return "ERROR";
  }
  return "?";
}

const char* to_string(LifecycleEvent event) {
  switch (event) {
    case LifecycleEvent::kConfigured:
      return "configured";
    case LifecycleEvent::kPeersMatched:
      return "peers matched";
    case LifecycleEvent::kStarted:
      return "tick 0";
    case LifecycleEvent::kPaused:
      return "pause";
    case LifecycleEvent::kResumed:
      return "resume";
    case LifecycleEvent::kStopped:
      return "stop";
    case LifecycleEvent::kFailed:
      return "failure";
  }
  return "?";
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
