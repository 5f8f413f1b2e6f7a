# hil-clock: the clock master of a distributed run (docs/lockstep.md), the DDS side of the clock
# core's ports (hil_clock_core, clock/).
add_executable(hil-clock clock_main.cpp)
target_link_libraries(hil-clock PRIVATE hil::clock_core hil::node hil::warnings)
