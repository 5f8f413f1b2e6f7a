# hil-actuator-passthrough: an ideal actuator (delta = u), the example participant of
# docs/architecture.md "Adding a participant" (tests/distributed/passthrough.sh).
add_executable(hil-actuator-passthrough passthrough_actuator.cpp)
target_link_libraries(hil-actuator-passthrough PRIVATE hil::node hil::warnings)
