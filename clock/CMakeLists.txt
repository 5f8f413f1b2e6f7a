# hil_clock_core: the logic of hil-clock, the clock master of a distributed run (docs/lockstep.md):
# grants, acks, pause/resume/stop, overruns, the watchdog, behind two ports, the DDS side and
# time/signals, so tests/clock drives it with fakes in virtual time. No DDS. The executable hil-clock
# is in participants/clock/.
add_library(hil_clock_core STATIC src/clock_core.cpp src/clock_realtime.cpp src/clock_run.cpp)
target_include_directories(hil_clock_core PUBLIC include)
target_link_libraries(hil_clock_core PUBLIC hil::process Threads::Threads PRIVATE hil::warnings)
add_library(hil::clock_core ALIAS hil_clock_core)
