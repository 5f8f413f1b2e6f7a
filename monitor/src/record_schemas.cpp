#include "hil/monitor/record_schemas.hpp"

#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace hil::monitor {

std::string resolve_idl(const std::string& file, const std::map<std::string, std::string>& files) {
  std::string out;
  std::set<std::string> done, open;
  std::function<void(const std::string&, const std::string&)> add = [&](const std::string& name,
                                                                        const std::string& from) {
    if (done.count(name) != 0) return;
    if (open.count(name) != 0) throw std::runtime_error("IDL include cycle at " + name);
    const auto it = files.find(name);
    if (it == files.end()) {
      throw std::runtime_error("IDL file " + name + " not embedded" +
                               (from.empty() ? std::string() : " (included by " + from + ")"));
    }
    open.insert(name);
    std::istringstream in(it->second);
    std::string line, body;
    while (std::getline(in, line)) {
      const auto first = line.find_first_not_of(" \t");
      if (first != std::string::npos && line[first] == '#') {
        // #include "X.idl": X first. Other directives are the include guards.
        const auto quote = line.find('"', first);
        if (line.compare(first, 8, "#include") == 0 && quote != std::string::npos) {
          const auto end = line.find('"', quote + 1);
          add(line.substr(quote + 1, end - quote - 1), name);
        }
        continue;
      }
      body += line + "\n";
    }
    open.erase(name);
    done.insert(name);
    out += "// ---- " + name + "\n" + body;
  };
  add(file, "");
  return out;
}

std::string idl_schema(const std::string& type_name) {
  const std::string prefix = "hil::";
  if (type_name.compare(0, prefix.size(), prefix) != 0) {
    throw std::runtime_error("not a type of the contract: " + type_name);
  }
  return resolve_idl(type_name.substr(prefix.size()) + ".idl", embedded_idl_files());
}

}  // namespace hil::monitor
