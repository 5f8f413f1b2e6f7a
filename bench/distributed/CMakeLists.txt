# The distributed lockstep benchmark is a script (bench/distributed/run.sh); it needs the node
# executables and hil-run. `cmake --build build --target bench-distributed` runs it.
add_custom_target(bench-distributed
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --build ${CMAKE_BINARY_DIR}
  DEPENDS hil-run hil-clock hil-plant hil-actuator hil-controller hil-latency
  USES_TERMINAL
  COMMENT "Distributed lockstep benchmark (docs/benchmarks.md)")
