# hil_node: the runtime every lockstep participant shares (docs/lockstep.md): its DDS participant,
# the run configuration handshake, the status heartbeat, the clock's ticks, step acknowledgements
# and the step inputs (hil/framework/node.hpp, hil/framework/step_input.hpp; namespace hil::common).
add_library(hil_node STATIC src/node.cpp src/step_input.cpp)
target_include_directories(hil_node PUBLIC include)
target_link_libraries(hil_node PUBLIC hil::dds hil::scenario PRIVATE hil::warnings)
add_library(hil::node ALIAS hil_node)
