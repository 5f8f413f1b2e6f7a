# The bottom plumbing, written once and used by every process. It includes and links nothing above
# it (no core, no scenario, no recorder, no participant framework: scripts/check-deps.py):
#   hil_process  — command-line conventions (the real-time flags of a run too: realtime_options.hpp),
#                  named loggers, clean shutdown, who holds which role and what was rejected
#                  (trust.hpp) (no DDS)
#   hil_dds      — the one participant factory, transport profiles, QoS, typed publisher/subscriber
#   hil_protocol — the step protocol without DDS: stamp checks, the input schedule, the watchdogs and
#                  the ack rule (hil/common/protocol/), shared by every DDS binding (no DDS)
#   hil_step     — header-only: t_k from integer ns and the link delay line (hil/common/step.hpp), shared
#                  by hil-sim, the nodes, the recorder and the Cyclone plant (no DDS)
#   hil_text     — header-only text helpers (hil/common/text.hpp: XML/HTML escaping), shared by the
#                  monitor's report and the Cyclone plant's configuration; the names of an enum's
#                  values as a table (hil/common/enum_names.hpp)
# The topic and participant names are in hil/common/names.hpp. The scenario (hil_scenario) is in
# scenario/, the run folder (hil_record) in recorder/, the node runtime (hil_node) in
# participants/framework/.
add_library(hil_process STATIC src/process.cpp src/timing.cpp src/lifecycle.cpp src/self_child.cpp
                        src/trust.cpp src/names.cpp src/realtime_options.cpp)
target_include_directories(hil_process PUBLIC include)
target_link_libraries(hil_process PUBLIC CLI11::CLI11 spdlog::spdlog PRIVATE hil::warnings)
add_library(hil::process ALIAS hil_process)

add_library(hil_protocol STATIC src/protocol/stamp.cpp src/protocol/step_schedule.cpp
                         src/protocol/watchdog.cpp)
target_include_directories(hil_protocol PUBLIC include)
target_link_libraries(hil_protocol PUBLIC hil_process PRIVATE hil::warnings)
add_library(hil::protocol ALIAS hil_protocol)

add_library(hil_step INTERFACE)
target_include_directories(hil_step INTERFACE include)
target_compile_features(hil_step INTERFACE cxx_std_17)
add_library(hil::step ALIAS hil_step)

add_library(hil_text INTERFACE)
target_include_directories(hil_text INTERFACE include)
target_compile_features(hil_text INTERFACE cxx_std_17)
add_library(hil::text ALIAS hil_text)

include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
