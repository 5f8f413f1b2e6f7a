# hil-monitor record (docs/monitor-record.md).
# The MCAP writer and the embedded schemas, read back by a parser written from the spec.
hil_add_gtest(NAME mcap_writer_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mcap_writer_test.cpp
  LIBS hil::monitor_mcap hil::monitor_schemas LABELS unit TIMEOUT 60)

