// Readable one-line text of every topic type of the contract (idl/hil/*.idl), with units: what
// `hil-monitor echo` prints. Angles are shown in degrees next to the radians on the wire.
#pragma once

#include <string>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorOutput.h"
#include "hil/ClockTick.h"
#include "hil/ControllerDiagnostics.h"
#include "hil/ParticipantStatus.h"
#include "hil/PlantState.h"
#include "hil/Reference.h"
#include "hil/RunConfig.h"
#include "hil/StepAck.h"

namespace hil::monitor {

std::string format(const hil::StepStamp& stamp);
std::string format(const hil::PlantState& s);
std::string format(const hil::ActuatorCommand& s);
std::string format(const hil::ActuatorOutput& s);
std::string format(const hil::Reference& s);
std::string format(const hil::ControllerDiagnostics& s);
std::string format(const hil::ClockTick& s);
std::string format(const hil::StepAck& s);
std::string format(const hil::ParticipantStatus& s);
std::string format(const hil::RunConfig& s);

const char* mode_name(hil::ParticipationMode mode);

}  // namespace hil::monitor
