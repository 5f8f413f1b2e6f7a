#include "hil/framework/participant_host.hpp"

#include <cstring>

namespace hil::common {

double input_max_age_periods(const Scenario& scenario, const char* topic) {
  if (std::strcmp(topic, topics::kPlantState) == 0) return scenario.watchdog.state_max_age_periods;
  if (std::strcmp(topic, topics::kActuatorCommand) == 0) {
    return scenario.watchdog.command_max_age_periods;
  }
  return scenario.watchdog.output_max_age_periods;
}

std::string missing_readers(const char* topic, const char* consumer, bool recorded,
                            bool recorder_in_run, std::size_t reliable_readers) {
  const bool recorder = recorded && recorder_in_run;
  const std::size_t needed = (consumer != nullptr ? 1u : 0u) + (recorder ? 1u : 0u);
  if (reliable_readers >= needed) return "";
  std::string who = consumer != nullptr ? consumer : "";
  if (recorder) who += who.empty() ? "recorder" : " and recorder";
  return who + " reading " + topic + " (" + std::to_string(reliable_readers) + " of " +
         std::to_string(needed) + " reliable readers)";
}

}  // namespace hil::common
