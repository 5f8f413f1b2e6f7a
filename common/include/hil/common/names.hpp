// Participant names and topic names of the testbench (docs/topics.md), without DDS: the clock's
// core and the nodes name the same things. names::check and producer_of are defined in hil_process
// (src/names.cpp).
#pragma once

#include <cstring>
#include <string>

namespace hil::common {

// Participant names and topic names of the testbench (docs/topics.md).
namespace names {
inline constexpr const char* kClock = "clock";
inline constexpr const char* kPlant = "plant";
inline constexpr const char* kActuator = "actuator";
inline constexpr const char* kController = "controller";
inline constexpr const char* kRecorder = "recorder";
// "" if `name` can be a participant's name (1 to 31 letters, digits, '_', '-', '.': it goes into
// ParticipantStatus and the clock's --required), else why not.
std::string check(const std::string& name);
// The role whose samples `role` steps on (the loop plant -> controller -> actuator -> plant):
// plant <- actuator, actuator <- controller, controller <- plant; "" for any other name.
const char* producer_of(const std::string& role);
}  // namespace names
namespace topics {
inline constexpr const char* kTick = "hil/clock/tick";
inline constexpr const char* kControl = "hil/clock/control";
inline constexpr const char* kAck = "hil/clock/ack";
inline constexpr const char* kRunConfig = "hil/run/config";
inline constexpr const char* kStatus = "hil/participant/status";
inline constexpr const char* kPlantState = "hil/plant/state";
inline constexpr const char* kActuatorCommand = "hil/actuator/command";
inline constexpr const char* kActuatorOutput = "hil/actuator/output";
inline constexpr const char* kReference = "hil/controller/reference";
inline constexpr const char* kDiagnostics = "hil/controller/diagnostics";

// The role whose participant alone may write `topic` in a run (docs/topics.md, "Who may write
// what"): the clock for the run configuration and the ticks, the plant for its state, the
// controller for its command, reference and diagnostics, the actuator for its output; nullptr for
// the status and ack topics (every participant writes them) and any other topic.
inline const char* writer_role(const char* topic) {
  if (topic == nullptr) return nullptr;
  if (std::strcmp(topic, kPlantState) == 0) return names::kPlant;
  if (std::strcmp(topic, kActuatorOutput) == 0) return names::kActuator;
  if (std::strcmp(topic, kActuatorCommand) == 0 || std::strcmp(topic, kReference) == 0 ||
      std::strcmp(topic, kDiagnostics) == 0) {
    return names::kController;
  }
  if (std::strcmp(topic, kTick) == 0 || std::strcmp(topic, kControl) == 0 ||
      std::strcmp(topic, kRunConfig) == 0) {
    return names::kClock;
  }
  return nullptr;
}
}  // namespace topics

}  // namespace hil::common
