# The recorded quantities: the one table (hil/recorder/record_fields.hpp) against the run folder's
# earlier bytes, and its JSON copy for the code that is not C++ (monitor/web/record_fields.json).
hil_add_gtest(NAME recorder_fields_test SOURCES record_fields_test.cpp LIBS hil::record)
target_compile_definitions(recorder_fields_test PRIVATE
  HIL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data" HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The committed JSON equals what the table gives (regenerate: hil-record-fields > that file).
add_test(NAME recorder.fields_json
  COMMAND ${CMAKE_COMMAND} -DGENERATOR=$<TARGET_FILE:hil-record-fields>
          -DEXPECTED=${PROJECT_SOURCE_DIR}/monitor/web/record_fields.json
          -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_fields_json.cmake)
set_tests_properties(recorder.fields_json PROPERTIES LABELS "unit" TIMEOUT 30)
