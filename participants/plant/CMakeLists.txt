# hil-plant: the thin lockstep node around the plant core (docs/lockstep.md).
add_executable(hil-plant plant_node.cpp)
target_link_libraries(hil-plant PRIVATE hil::node hil::step hil::warnings)
