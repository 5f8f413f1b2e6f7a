# hil_node: the runtime every lockstep participant shares (docs/lockstep.md): its DDS participant,
# the run configuration handshake, the status heartbeat, the clock's ticks, step acknowledgements
# the step inputs and the participant host (hil/framework/node.hpp, step_input.hpp, participant.hpp,
# participant_host.hpp; namespace hil::common).
# hil_node_options: the node's options and protocol timing alone (hil/framework/node_options.hpp,
# header-only), for programs that start or configure nodes without being one (hil-run's plan).
add_library(hil_node_options INTERFACE)
target_include_directories(hil_node_options INTERFACE options/include)
target_link_libraries(hil_node_options INTERFACE hil::dds hil::process)
add_library(hil::node_options ALIAS hil_node_options)

add_library(hil_node STATIC src/node.cpp src/node_status.cpp src/node_free_running.cpp src/step_input.cpp src/participant_host.cpp src/mock_rig.cpp)
target_include_directories(hil_node PUBLIC include)
target_link_libraries(hil_node PUBLIC hil::node_options hil::dds hil::protocol hil::scenario
                      PRIVATE hil::warnings)
add_library(hil::node ALIAS hil_node)
