// The scenario reader's entry point, private to hil_scenario: a parsed TOML table (bases merged,
// overrides applied: scenario_load.cpp) to a checked Scenario (scenario_reader.cpp).
#pragma once

#include <string>

#include <toml++/toml.h>

#include "hil/scenario/scenario.hpp"

namespace hil::common::scenario_detail {

// Every key checked against the parameter table (type, range, known names), then the stabiliser
// trim, the nominal-model and actuator defaults of the controllers, and the cross-key checks.
// Throws ScenarioError naming the file and line a key was written at.
Scenario scenario_from_table(const toml::table& root, const std::string& source_name);

}  // namespace hil::common::scenario_detail
