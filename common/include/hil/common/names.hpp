// Participant names and topic names of the testbench (docs/topics.md), without DDS: the clock's
// core and the nodes name the same things. names::check is defined in hil_node.
#pragma once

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
}  // namespace topics

}  // namespace hil::common
