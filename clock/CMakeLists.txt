# hil-clock: the clock master of a distributed run (docs/lockstep.md).
add_executable(hil-clock clock_main.cpp)
target_link_libraries(hil-clock PRIVATE hil::node hil::warnings)
