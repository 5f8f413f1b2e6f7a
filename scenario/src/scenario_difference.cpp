// The first difference between two canonical scenario texts (scenario_canonical.cpp), for the
// message of a node that refuses a run whose scenario is not its own. Used by the Fast DDS nodes
// (hil_node) and the Cyclone plant alike, so it lives here, with no DDS.
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "hil/scenario/scenario.hpp"

namespace hil::common {
namespace {

// "key = value" lines of a canonical scenario, keyed by "table.key" (lists of tables by index).
std::vector<std::pair<std::string, std::string>> keyed_lines(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(text);
  std::string line, table;
  std::map<std::string, int> list_index;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.rfind("[[", 0) == 0) {
      const std::string name = line.substr(2, line.size() - 4);
      table = name + "[" + std::to_string(list_index[name]++) + "]";
    } else if (line[0] == '[') {
      table = line.substr(1, line.size() - 2);
    } else if (const auto eq = line.find(" = "); eq != std::string::npos) {
      out.emplace_back((table.empty() ? "" : table + ".") + line.substr(0, eq),
                       line.substr(eq + 3));
    }
  }
  return out;
}

}  // namespace

std::string describe_scenario_difference(const std::string& mine, const std::string& run) {
  if (mine == run) return "";
  const auto a = keyed_lines(mine);
  const auto b = keyed_lines(run);
  std::map<std::string, std::string> theirs(b.begin(), b.end());
  for (const auto& [key, value] : a) {
    const auto it = theirs.find(key);
    if (it == theirs.end()) return key + ": mine " + value + ", absent from the run's";
    if (it->second != value) return key + ": mine " + value + ", run " + it->second;
  }
  std::map<std::string, std::string> ours(a.begin(), a.end());
  for (const auto& [key, value] : b) {
    if (ours.count(key) == 0u) return key + ": absent from mine, run " + value;
  }
  return "the scenario texts differ";
}

}  // namespace hil::common
