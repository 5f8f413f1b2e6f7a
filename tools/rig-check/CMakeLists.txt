# hil-rig-check: the conformance check of one participant (plant, actuator or controller) in a run
# of the testbench (docs/rig-check.md). It starts hil-run --external ROLE (found next to itself),
# watches the run with hil-monitor's observer participant and best-effort QoS, and judges the
# contract items (judge*.cpp: pure, no DDS).
add_executable(hil-rig-check main.cpp check_start.cpp check_supervise.cpp processes.cpp
  run_folder.cpp report.cpp observer.cpp judge.cpp judge_participant.cpp judge_samples.cpp
  judge_stops.cpp)
target_link_libraries(hil-rig-check PRIVATE hil::launcher hil::monitor_live hil::node hil::record
  hil::actuator_core nlohmann_json::nlohmann_json hil::warnings)
# The default scenario: the source tree's Example 9 (or scenarios/... in the working directory).
target_compile_definitions(hil-rig-check PRIVATE
  HIL_RIG_CHECK_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml")
