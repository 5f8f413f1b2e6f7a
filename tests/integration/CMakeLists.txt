# Integration tests: real processes over real Fast DDS (loopback profile). Run inside a private
# network namespace: unshare -n bash -c 'ip link set lo up; ctest --test-dir build -L integration'
add_executable(hil-echo-peer echo_peer.cpp)
target_link_libraries(hil-echo-peer PRIVATE hil::dds hil::process hil::warnings)
set_target_properties(hil-echo-peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

hil_add_gtest(NAME dds_integration_test
  SOURCES echo_test.cpp latency_test.cpp
  LIBS hil::dds nlohmann_json::nlohmann_json
  LABELS integration
  TIMEOUT 120)
add_dependencies(dds_integration_test hil-echo-peer hil-latency)
target_compile_definitions(dds_integration_test PRIVATE
  HIL_ECHO_PEER="$<TARGET_FILE:hil-echo-peer>"
  HIL_LATENCY="$<TARGET_FILE:hil-latency>")
