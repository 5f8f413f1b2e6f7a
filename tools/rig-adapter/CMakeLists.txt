# hil-rig-adapter-template: a template free-running plant rig adapter (README.md here). It uses the
# project's DDS plumbing (participant factory, transport profiles, QoS) and the scenario loader for
# its simulated aircraft, and not the node runtime (hil::node): the protocol is spelled out in
# main.cpp, on the rules of hil_protocol (lifecycle, period clock, clock watch); rig_io.hpp is the
# rig's I/O, the part a lab replaces.
add_executable(hil-rig-adapter-template main.cpp)
target_link_libraries(hil-rig-adapter-template PRIVATE hil::dds hil::protocol hil::scenario hil::process
  hil::warnings)
