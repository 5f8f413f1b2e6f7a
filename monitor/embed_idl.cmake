# Build-time step of hil-monitor record: embeds idl/hil/*.idl in the binary (the MCAP schemas), so
# hil-monitor does not need the source tree.
#   cmake -DIDL_DIR=<idl/hil> -DOUTPUT=<file.cpp> -P embed_idl.cmake
file(GLOB files "${IDL_DIR}/*.idl")
list(SORT files)
set(body "")
foreach(path ${files})
  get_filename_component(name "${path}" NAME)
  file(READ "${path}" text)
  string(FIND "${text}" ")hil_idl\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${path} contains the raw-string delimiter )hil_idl\"")
  endif()
  string(APPEND body "      {\"${name}\", R\"hil_idl(${text})hil_idl\"},\n")
endforeach()
file(WRITE "${OUTPUT}.tmp"
"// Generated at build time by monitor/embed_idl.cmake from idl/hil/*.idl: do not edit.
#include \"hil/monitor/record_schemas.hpp\"

namespace hil::monitor {

const std::map<std::string, std::string>& embedded_idl_files() {
  static const std::map<std::string, std::string> files = {
${body}  };
  return files;
}

}  // namespace hil::monitor
")
# Only a changed text touches the output (no needless rebuilds).
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUTPUT}.tmp" "${OUTPUT}")
file(REMOVE "${OUTPUT}.tmp")
