# Interop with Cyclone DDS (docs/cyclone-plant.md): hil-plant-cyclone in a Fast DDS run, and the
# project's topics read by a Cyclone reader. The script re-runs itself in a private network
# namespace (unshare -n) like tests/distributed; bounded waits; label integration.
set(HIL_CYCLONE_TEST_ENV
  HIL_BIN=${CMAKE_BINARY_DIR}/bin
  HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests
  HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR})
add_test(NAME cyclone.plant_equals_sim
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plant_equals_sim.sh
          ${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml)
add_test(NAME cyclone.refuses_mismatch
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/refuses_mismatch.sh)
set_tests_properties(cyclone.plant_equals_sim cyclone.refuses_mismatch PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  ENVIRONMENT "${HIL_CYCLONE_TEST_ENV}")
set_tests_properties(cyclone.plant_equals_sim PROPERTIES TIMEOUT 300)
set_tests_properties(cyclone.refuses_mismatch PROPERTIES TIMEOUT 90)
