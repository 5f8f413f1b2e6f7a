// Loading a scenario: the file read and parsed as TOML, its `base` chain merged under it, the
// --set overrides applied over both, and the result handed to the reader (scenario_reader.hpp).
#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "hil/scenario/scenario.hpp"
#include "scenario_reader.hpp"

namespace hil::common {
namespace {

using scenario_detail::scenario_from_table;

toml::table parse_table(const std::string& text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    const std::string file = e.source().path ? *e.source().path : source_name;
    throw ScenarioError(file, static_cast<int>(e.source().begin.line), "",
                        "malformed TOML: " + std::string(e.description()));
  }
}

std::string read_text(const std::string& path, const std::string& referenced_from) {
  std::ifstream in(path);
  if (!in) {
    throw ScenarioError(referenced_from.empty() ? path : referenced_from, 0,
                        referenced_from.empty() ? "" : "base",
                        referenced_from.empty() ? "cannot open the scenario file"
                                                : "cannot open base file " + path);
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Deep merge: tables merge key by key, anything else (values, arrays, lists of tables) is replaced.
void merge_into(toml::table& target, const toml::table& source) {
  for (const auto& [key, node] : source) {
    auto* existing = target.get(key);
    if (existing != nullptr && existing->is_table() && node.is_table()) {
      merge_into(*existing->as_table(), *node.as_table());
    } else {
      target.insert_or_assign(key, node);
    }
  }
}

// A file's table with its `base` chain resolved (base first, this file over it).
toml::table resolve_bases(toml::table table, const std::string& source_name, int depth) {
  const auto* base = table.get("base");
  if (base == nullptr) return table;
  if (!base->is_string()) {
    throw ScenarioError(source_name, static_cast<int>(base->source().begin.line), "base",
                        "wrong type: expected a file name relative to this file");
  }
  if (depth > 8) {
    throw ScenarioError(source_name, static_cast<int>(base->source().begin.line), "base",
                        "more than 8 nested base files (a cycle?)");
  }
  const std::filesystem::path dir = std::filesystem::path(source_name).parent_path();
  const std::string base_path = (dir / base->as_string()->get()).lexically_normal().string();
  const std::string where = source_name + ":" + std::to_string(base->source().begin.line);
  toml::table merged =
      resolve_bases(parse_table(read_text(base_path, where), base_path), base_path, depth + 1);
  table.erase("base");
  merge_into(merged, table);
  return merged;
}

toml::table with_overrides(toml::table root, const std::vector<std::string>& overrides) {
  for (const auto& assignment : overrides) {
    // KEY=VALUE with a TOML value; a bare word is taken as a string (law=pid).
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ScenarioError("--set", 0, assignment, "expected KEY=VALUE");
    }
    std::string key = assignment.substr(0, eq);
    std::string value = assignment.substr(eq + 1);
    // An element of a list of tables: LIST[N].KEY (disturbance.d_w[0].amplitude) sets KEY of the
    // N-th table only; a plain key replaces what it names, lists included.
    toml::table* target = &root;
    if (const auto open = key.find('['); open != std::string::npos) {
      const auto close = key.find(']', open);
      const std::string list_key = key.substr(0, open);
      const std::string index_text =
          close == std::string::npos ? "" : key.substr(open + 1, close - open - 1);
      if (close == std::string::npos || close + 1 >= key.size() || key[close + 1] != '.' ||
          index_text.empty() || index_text.find_first_not_of("0123456789") != std::string::npos ||
          index_text.size() > 6) {
        throw ScenarioError("--set", 0, key,
                            "expected LIST[N].KEY, e.g. disturbance.d_w[0].amplitude");
      }
      const std::size_t index = std::stoul(index_text);
      toml::node* node = root.at_path(list_key).node();
      toml::array* list = node != nullptr ? node->as_array() : nullptr;
      if (list == nullptr) {
        throw ScenarioError("--set", 0, key, "'" + list_key + "' is not a list of tables here");
      }
      if (index >= list->size() || !(*list)[index].is_table()) {
        throw ScenarioError("--set", 0, key,
                            "'" + list_key + "' has " + std::to_string(list->size()) +
                                " components, no [" + index_text + "]");
      }
      target = (*list)[index].as_table();
      key = key.substr(close + 2);
    }
    toml::table parsed;
    try {
      parsed = toml::parse(key + " = " + value, "--set " + assignment);
    } catch (const toml::parse_error&) {
      parsed = parse_table(key + " = \"" + value + "\"", "--set " + assignment);
    }
    merge_into(*target, parsed);
  }
  return root;
}

}  // namespace

Scenario parse_scenario(const std::string& toml_text, const std::string& source_name) {
  return scenario_from_table(resolve_bases(parse_table(toml_text, source_name), source_name, 0),
                             source_name);
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root = resolve_bases(parse_table(read_text(path, ""), path), path, 0);
  return scenario_from_table(with_overrides(std::move(root), overrides), path);
}

}  // namespace hil::common
