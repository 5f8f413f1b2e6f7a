# Benchmarks: each prints its times next to a reference kernel measured in the same run, as a ratio
# (this machine is shared and noisy). Results and commands: docs/benchmarks.md.
add_executable(hil-bench-cores cores_bench.cpp)
target_link_libraries(hil-bench-cores PRIVATE hil::sim benchmark::benchmark hil::warnings)
target_compile_definitions(hil-bench-cores PRIVATE HIL_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/distributed/CMakeLists.txt)
  add_subdirectory(distributed)
endif()

# The real-time benchmark's reference: a bare periodic thread (bench/realtime/run.sh).
add_executable(hil-bench-timer realtime/timer_reference.cpp)
target_link_libraries(hil-bench-timer PRIVATE hil::process hil::warnings)

# The real-time benchmark's same-run floor: a bare chain of three processes, three hops over Fast
# DDS at 1 kHz through the project's participant factory and per-step QoS (bench/realtime/run.sh).
add_executable(hil-bench-chain realtime/chain_floor.cpp)
target_link_libraries(hil-bench-chain PRIVATE hil::node hil::dds hil::process
  nlohmann_json::nlohmann_json hil::warnings)
