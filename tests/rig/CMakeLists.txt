# The template rig adapter (tools/rig-adapter, hil-rig-adapter-template) against the testbench: a
# real-time run with the plant free-running and external, the adapter started by hand; and its
# refusals. Real processes over real Fast DDS; the script re-runs itself inside a private network
# namespace (tests/distributed/lib.sh); every wait is bounded. Label: integration.
set(HIL_RIG_TEST_ENV
  HIL_BIN=${CMAKE_BINARY_DIR}/bin
  HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests
  HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR})

# hil_rig_test(NAME TIMEOUT case): template.sh CASE
function(hil_rig_test name timeout)
  add_test(NAME rig.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/template.sh ${ARGN})
  # RUN_SERIAL: a run is five busy processes on two cores (see tests/distributed/CMakeLists.txt).
  set_tests_properties(rig.${name} PROPERTIES
    LABELS integration
    RUN_SERIAL TRUE
    TIMEOUT ${timeout}
    ENVIRONMENT "${HIL_RIG_TEST_ENV}")
endfunction()

hil_rig_test(template_realtime 120 realtime)
hil_rig_test(template_no_clock 60 no_clock)
hil_rig_test(template_refuses_lockstep 90 lockstep)

# hil-rig-check (tools/rig-check, docs/rig-check.md) on participants whose conformance is known:
# check.sh CASE, each asserting the report's items (not only the exit status).
function(hil_rig_check_test name timeout)
  add_test(NAME rig.check.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check.sh ${name})
  set_tests_properties(rig.check.${name} PROPERTIES
    LABELS integration
    RUN_SERIAL TRUE
    TIMEOUT ${timeout}
    ENVIRONMENT "${HIL_RIG_TEST_ENV}")
endfunction()

hil_rig_check_test(template_realtime 150)
hil_rig_check_test(plant_lockstep 150)
hil_rig_check_test(plant_realtime 150)
hil_rig_check_test(plant_frozen 150)
hil_rig_check_test(by_hand 150)
hil_rig_check_test(bad_usage 60)
