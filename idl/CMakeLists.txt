# The contract: every topic type, one IDL file per type (idl/hil/*.idl).
# fastddsgen generates C++ into the build tree at build time; generated code is never committed.
# One fastddsgen call for all files, so files included by several IDLs (StepStamp) are written once.
find_program(FASTDDSGEN fastddsgen REQUIRED)

file(GLOB HIL_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hil/*.idl)
set(HIL_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated/hil)
set(HIL_IDL_SOURCES "")
set(HIL_IDL_HEADERS "")
foreach(idl ${HIL_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  list(APPEND HIL_IDL_SOURCES ${HIL_IDL_OUT}/${stem}.cxx ${HIL_IDL_OUT}/${stem}PubSubTypes.cxx)
  list(APPEND HIL_IDL_HEADERS ${HIL_IDL_OUT}/${stem}.h ${HIL_IDL_OUT}/${stem}PubSubTypes.h)
endforeach()

add_custom_command(
  OUTPUT ${HIL_IDL_SOURCES} ${HIL_IDL_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HIL_IDL_OUT} ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen-tmp
  # -replace: without it fastddsgen silently keeps existing files and IDL edits never reach the code.
  # -t: its preprocessed copies (NAME.idl.cc) go to this build's own folder, not to /tmp under a
  # fixed name, where two builds on one machine (two checkouts) overwrote each other's.
  COMMAND ${FASTDDSGEN} -replace -cs -t ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen-tmp -d ${HIL_IDL_OUT}
          -I ${CMAKE_CURRENT_SOURCE_DIR}/hil ${HIL_IDL_FILES}
  DEPENDS ${HIL_IDL_FILES}
  COMMENT "fastddsgen: generating the IDL contract"
  VERBATIM)

add_library(hil_idl STATIC ${HIL_IDL_SOURCES} ${HIL_IDL_HEADERS})
target_include_directories(hil_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil_idl PUBLIC fastrtps fastcdr)
set_target_properties(hil_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(hil::idl ALIAS hil_idl)

# The IDL directory, for tools that need the source files (Cyclone idlc, the MCAP recorder's schemas).
set(HIL_IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/hil CACHE INTERNAL "IDL source directory")
