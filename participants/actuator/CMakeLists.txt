# hil-actuator: the thin lockstep node around the actuator core (docs/lockstep.md).
add_executable(hil-actuator actuator_node.cpp)
target_link_libraries(hil-actuator PRIVATE hil::node hil::step hil::warnings)
