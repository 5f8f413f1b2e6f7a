# hil-plant-cyclone: the plant participant on Cyclone DDS's C API (docs/cyclone-plant.md). It shares
# the IDL contract (compiled here by Cyclone's idlc), the pure cores, the scenario and the DDS-free
# step protocol (hil_protocol, hil_process) with the rest of the testbench: no hil_dds, no hil_node,
# no Fast DDS. What is here is the Cyclone binding.
option(HIL_WITH_CYCLONE "Build hil-plant-cyclone and hil-cyclone-echo on Cyclone DDS" ON)
if(NOT HIL_WITH_CYCLONE)
  return()
endif()
find_package(CycloneDDS CONFIG QUIET)
if(NOT CycloneDDS_FOUND)
  message(FATAL_ERROR
    "HIL_WITH_CYCLONE is ON but Cyclone DDS was not found (Debian 12: apt-get install "
    "cyclonedds-dev cyclonedds-tools); configure with -DHIL_WITH_CYCLONE=OFF to build without it")
endif()
find_program(HIL_IDLC idlc)
if(NOT HIL_IDLC)
  message(FATAL_ERROR "HIL_WITH_CYCLONE is ON but Cyclone's idlc was not found (cyclonedds-tools)")
endif()
if(NOT HIL_IDL_DIR)
  message(FATAL_ERROR "HIL_IDL_DIR is not set: add_subdirectory(idl) must come first")
endif()

# The contract compiled by idlc (C), one call per IDL file, into the build tree (never committed).
# Default extensibility final: the IDL marks every struct @final anyway, and Fast DDS 2.9 writes
# final types as plain CDR (XCDR1).
file(GLOB HIL_CYCLONE_IDL_FILES CONFIGURE_DEPENDS ${HIL_IDL_DIR}/*.idl)
set(HIL_CYCLONE_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated/hil_c)
set(HIL_CYCLONE_IDL_SOURCES "")
foreach(idl ${HIL_CYCLONE_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  add_custom_command(
    OUTPUT ${HIL_CYCLONE_IDL_OUT}/${stem}.c ${HIL_CYCLONE_IDL_OUT}/${stem}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${HIL_CYCLONE_IDL_OUT}
    COMMAND ${HIL_IDLC} -x final -I ${HIL_IDL_DIR} -o ${HIL_CYCLONE_IDL_OUT} ${idl}
    DEPENDS ${HIL_CYCLONE_IDL_FILES}
    COMMENT "idlc: ${stem}.idl (Cyclone DDS C types)"
    VERBATIM)
  list(APPEND HIL_CYCLONE_IDL_SOURCES ${HIL_CYCLONE_IDL_OUT}/${stem}.c)
endforeach()
add_library(hil_cyclone_idl STATIC ${HIL_CYCLONE_IDL_SOURCES})
target_include_directories(hil_cyclone_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil_cyclone_idl PUBLIC CycloneDDS::ddsc)
add_library(hil::cyclone_idl ALIAS hil_cyclone_idl)

# The binding: Cyclone configuration (loopback only, no multicast), the QoS presets mirrored from
# common/src/dds/qos.cpp, the participant's runtime and the plant participant on hil_protocol (the
# step protocol of docs/lockstep.md, without DDS).
add_library(hil_cyclone STATIC
  src/config.cpp
  src/qos.cpp
  src/bind_guard.cpp
  src/support.cpp
  src/runtime.cpp
  src/plant_participant.cpp)
target_include_directories(hil_cyclone PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_cyclone
  PUBLIC hil::cyclone_idl hil::plant_core hil::scenario hil::protocol spdlog::spdlog
         Threads::Threads
  PRIVATE hil::step hil::process hil::text ${CMAKE_DL_LIBS} hil::warnings)
add_library(hil::cyclone ALIAS hil_cyclone)

add_executable(hil-plant-cyclone src/hil_plant_cyclone.cpp)
target_link_libraries(hil-plant-cyclone PRIVATE hil::cyclone CLI11::CLI11 hil::warnings)

# A second Cyclone reader of the project's topics (status, controller diagnostics) for the test.
add_executable(hil-cyclone-echo src/hil_cyclone_echo.cpp)
target_link_libraries(hil-cyclone-echo PRIVATE hil::cyclone hil::process CLI11::CLI11
  nlohmann_json::nlohmann_json hil::warnings)
