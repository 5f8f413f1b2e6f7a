# hil-monitor record (docs/monitor-record.md).
# The MCAP writer and the embedded schemas, read back by a parser written from the spec.
hil_add_gtest(NAME mcap_writer_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mcap_writer_test.cpp
  LIBS hil::monitor_mcap hil::monitor_schemas LABELS unit TIMEOUT 60)

# Against live runs (real processes over real Fast DDS, DDS domains 210-220): a lockstep run at
# full speed recorded in the barrier (byte-identical to hil-sim, every step in the MCAP, the npm
# check with @mcap/core and Foxglove's OMG IDL decoder), a best-effort recording, bad input, and
# memory bounded on a longer run.
foreach(part barrier besteffort badinput memory)
  add_test(NAME monitor.record.${part}
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/record.sh ${part})
  set_tests_properties(monitor.record.${part} PROPERTIES
    LABELS integration
    RUN_SERIAL TRUE
    TIMEOUT 300
    ENVIRONMENT "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
