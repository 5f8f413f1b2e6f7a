# hil-run --dashboard (launcher/src/hil_run_main.cpp).
add_test(NAME monitor.hil_run_dashboard COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hil_run_dashboard.sh)
set_tests_properties(monitor.hil_run_dashboard PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  TIMEOUT 180
  ENVIRONMENT "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
