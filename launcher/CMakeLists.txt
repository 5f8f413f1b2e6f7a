# hil-run: the launcher of a distributed run and its in-process recorder (docs/running-distributed.md).
#   hil_launcher — process supervision (process groups, parent-death signal, bounded reaping, the
#                  Fast DDS /dev/shm leftovers: supervisor), and hil-run in small units: the run
#                  plan (command line → children's command lines), the run supervisor (its state
#                  and transitions, driven through an interface), the dashboard hook, the outcome
#                  and metrics, the summary; the recorder is hil::recorder (recorder/)
#   hil-run      — the executable: the wiring of those units
add_library(hil_launcher STATIC
  src/supervisor.cpp
  src/run_plan.cpp
  src/keystore.cpp
  src/run_supervisor.cpp
  src/progress.cpp
  src/dashboard.cpp
  src/outcome.cpp
  src/summary.cpp)
target_include_directories(hil_launcher PUBLIC include)
# The library reads the recorder's peer table and builds node options, but neither links the node
# runtime nor hosts the recorder: hil-run does (it is the recorder's process).
target_link_libraries(hil_launcher PUBLIC hil::node_options hil::peer_status hil::scenario
                      hil::process PRIVATE hil::warnings)
add_library(hil::launcher ALIAS hil_launcher)

add_executable(hil-run src/hil_run_main.cpp)
target_link_libraries(hil-run PRIVATE hil::launcher hil::recorder hil::node hil::process hil::warnings)
# No scenario on the command line: the source tree's Example 9 (or scenarios/... in the working
# directory if the source tree is gone).
target_compile_definitions(hil-run PRIVATE
  HIL_DEFAULT_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml")
