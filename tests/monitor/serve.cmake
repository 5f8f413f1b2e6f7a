# hil-monitor serve (docs/monitor-dashboard.md): the history alone (unit), the dashboard in headless
# Chromium against a live run, and its refusals of bad input (integration).
hil_add_gtest(NAME test_monitor_serve SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/serve_history_test.cpp
  LIBS hil::monitor_serve)

set(hil_serve_env "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
add_test(NAME monitor.dashboard COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.sh)
set_tests_properties(monitor.dashboard PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  TIMEOUT 420
  ENVIRONMENT "${hil_serve_env};HIL_TEST_OUT=${CMAKE_CURRENT_BINARY_DIR}/dashboard")
# RUN_SERIAL: its clean-up (tests/distributed/lib.sh) checks all of /dev/shm for Fast DDS files
# and removes the unused ones, which must not meet another test's files.
add_test(NAME monitor.dashboard_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_errors.sh)
set_tests_properties(monitor.dashboard_errors PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  TIMEOUT 90
  ENVIRONMENT "${hil_serve_env}")
