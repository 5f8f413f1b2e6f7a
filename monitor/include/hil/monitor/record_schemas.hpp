// The MCAP schemas of hil-monitor record: the contract's IDL (idl/hil/*.idl), embedded in the
// binary at build time (monitor/embed_idl.cmake), each type's text with its includes resolved.
#pragma once

#include <map>
#include <string>

namespace hil::monitor {

// File name ("PlantState.idl") -> text, as in idl/hil/ when the binary was built.
const std::map<std::string, std::string>& embedded_idl_files();

// One self-contained IDL text for `file` out of `files`: every file it includes (transitively, each
// once, dependencies first) and then the file itself, with the preprocessor lines (#include, the
// include guards) left out: an MCAP omgidl schema is one text, and readers (Foxglove's omgidl
// parser) do not run a preprocessor. Throws std::runtime_error naming a missing include.
std::string resolve_idl(const std::string& file, const std::map<std::string, std::string>& files);

// The schema of a type of the contract: "hil::PlantState" -> resolve_idl("PlantState.idl").
std::string idl_schema(const std::string& type_name);

}  // namespace hil::monitor
