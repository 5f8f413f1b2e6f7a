# hil-monitor against a live run (integration: real processes over real Fast DDS).
add_test(NAME monitor.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_cli.sh)
# Every wait in it is bounded by its own option (60 s each); the timeout is above their sum.
set_tests_properties(monitor.cli PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  TIMEOUT 420
  ENVIRONMENT "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# Each part's own tests (one owner each).
include(${CMAKE_CURRENT_SOURCE_DIR}/record.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/serve.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/report.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/metrics.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/launcher.cmake OPTIONAL)
