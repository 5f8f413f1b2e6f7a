# The live control metrics (pure).
hil_add_gtest(NAME monitor_metrics_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/loop_metrics_test.cpp
  LIBS hil::monitor_metrics)
