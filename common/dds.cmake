# hil_dds: the one participant factory (transport profiles built in code), QoS presets, typed
# writer/reader helpers over the generated IDL types, and the per-run domain id helper.
# Only src/dds/participant.cpp calls create_participant.
add_library(hil_dds STATIC
  src/dds/transport.cpp
  src/dds/qos.cpp
  src/dds/endpoint.cpp
  src/dds/participant.cpp
  src/dds/domain.cpp)
target_include_directories(hil_dds PUBLIC include)
target_link_libraries(hil_dds PUBLIC hil::idl hil::process fastrtps Threads::Threads
  PRIVATE OpenSSL::Crypto hil::warnings)
add_library(hil::dds ALIAS hil_dds)

