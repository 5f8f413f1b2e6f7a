# hil-clock: the clock master of a distributed run (docs/lockstep.md).
# hil_clock_core: its logic (grants, acks, pause/resume/stop, overruns, the watchdog) behind two
# ports, the DDS side and time/signals, so tests/clock drives it with fakes in virtual time. No DDS.
add_library(hil_clock_core STATIC src/clock_core.cpp src/clock_realtime.cpp src/clock_run.cpp)
target_include_directories(hil_clock_core PUBLIC include)
target_link_libraries(hil_clock_core PUBLIC hil::process Threads::Threads PRIVATE hil::warnings)
add_library(hil::clock_core ALIAS hil_clock_core)

add_executable(hil-clock clock_main.cpp)
target_link_libraries(hil-clock PRIVATE hil::clock_core hil::node hil::warnings)
