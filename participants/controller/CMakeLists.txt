# hil-controller: the thin lockstep node around the controller core (docs/lockstep.md).
add_executable(hil-controller controller_node.cpp)
target_link_libraries(hil-controller PRIVATE hil::node hil::step hil::warnings)
