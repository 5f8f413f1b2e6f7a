# hil-monitor report (docs/monitor-report.md): unit tests of the pure parts, and the integration
# test against a live hil-run and a hil-sim run (rendered in headless Chromium).
# As hil_add_gtest (cmake/HilTesting.cmake), plus a "monitor.report." prefix so that
# `ctest -R report` selects these cases together with the integration test.
add_executable(monitor_report_test
  ${CMAKE_CURRENT_SOURCE_DIR}/report_data_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/report_svg_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/report_html_test.cpp)
target_link_libraries(monitor_report_test PRIVATE hil::monitor_report GTest::gtest GTest::gtest_main
                                                  hil::warnings)
set_target_properties(monitor_report_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(monitor_report_test DISCOVERY_TIMEOUT 60 TEST_PREFIX "monitor.report."
  PROPERTIES LABELS unit TIMEOUT 60)

add_test(NAME monitor.report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report.sh)
set_tests_properties(monitor.report PROPERTIES
  LABELS integration
  RUN_SERIAL TRUE
  TIMEOUT 240
  ENVIRONMENT "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
