# hil_scenario: scenario files -> plain structs with units, defaults and checked ranges, and the
# factories that assemble the pure cores from them (no DDS). It sits above the cores (it includes
# and links them) and below everything that runs a scenario: the in-process runner, the nodes'
# framework, the recorder, the campaign, the tools.
add_library(hil_scenario STATIC
  src/scenario_params.cpp
  src/scenario_reader.cpp
  src/scenario_load.cpp
  src/scenario_canonical.cpp
  src/scenario_difference.cpp
  src/scenario_doc.cpp
  src/scenario_factories.cpp)
target_include_directories(hil_scenario PUBLIC include)
target_link_libraries(hil_scenario
  PUBLIC hil::plant_core hil::actuator_core hil::controller_core
  PRIVATE hil::text tomlplusplus::tomlplusplus hil::warnings)
add_library(hil::scenario ALIAS hil_scenario)
