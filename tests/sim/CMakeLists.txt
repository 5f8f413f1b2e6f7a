# The in-process runner: schedule, determinism, the paper scenarios, and the hil-sim command line.
hil_add_gtest(NAME sim_runner_test SOURCES runner_test.cpp LIBS hil::sim TIMEOUT 300)
target_compile_definitions(sim_runner_test PRIVATE HIL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_test(NAME sim_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:hil-sim>
  ${PROJECT_SOURCE_DIR}/scenarios)
set_tests_properties(sim_cli PROPERTIES LABELS "integration" TIMEOUT 120)
