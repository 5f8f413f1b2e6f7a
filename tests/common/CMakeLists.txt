# Tests of the shared plumbing. The dds_* tests create DDS participants (loopback profile): run them
# inside a private network namespace, `unshare -n bash -c 'ip link set lo up; ctest ...'`.
hil_add_gtest(NAME dds_test
  SOURCES
    dds_transport_test.cpp
    dds_exchange_test.cpp
    dds_qos_test.cpp
  LIBS hil::dds
  LABELS unit
  TIMEOUT 60)
add_executable(hil-test-flood hil_test_flood.cpp)
target_link_libraries(hil-test-flood PRIVATE hil::dds hil::warnings)
set_target_properties(hil-test-flood PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(dds_test hil-test-flood)
target_compile_definitions(dds_test PRIVATE HIL_TEST_FLOOD="$<TARGET_FILE:hil-test-flood>")

# Other suites of this folder (scenario loader, run records) are owned elsewhere.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scenario.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/scenario.cmake)
endif()

hil_add_gtest(NAME timing_test SOURCES timing_test.cpp LIBS hil::process LABELS unit TIMEOUT 30)
hil_add_gtest(NAME lifecycle_test SOURCES lifecycle_test.cpp LIBS hil::process LABELS unit TIMEOUT 30)
hil_add_gtest(NAME trust_test SOURCES trust_test.cpp LIBS hil::process LABELS unit TIMEOUT 30)
hil_add_gtest(NAME text_test SOURCES text_test.cpp LIBS hil::process hil::text LABELS unit TIMEOUT 30)
hil_add_gtest(NAME protocol_test SOURCES protocol_test.cpp LIBS hil::protocol LABELS unit TIMEOUT 30)
# The PlantState table (hil/scenario/plant_state_fields.hpp) against the hand-written fills and the
# record table; hil::idl for a generated Fast DDS type to copy into.
hil_add_gtest(NAME plant_state_fields_test SOURCES plant_state_fields_test.cpp
  LIBS hil::scenario hil::record_fields hil::idl LABELS unit TIMEOUT 30)
