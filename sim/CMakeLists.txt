# The in-process runner: the cores and the distributed run's per-step schedule in one process.
add_library(hil_sim STATIC src/in_process_runner.cpp)
target_include_directories(hil_sim PUBLIC include)
target_link_libraries(hil_sim PUBLIC hil::record hil::scenario PRIVATE hil::step hil::warnings)
add_library(hil::sim ALIAS hil_sim)

add_executable(hil-sim src/hil_sim_main.cpp)
target_link_libraries(hil-sim PRIVATE hil::sim hil::process hil::warnings)
