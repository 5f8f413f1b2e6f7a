// The canonical writer: a Scenario as TOML text with every key explicit, in the parameter table's
// order, numbers in their shortest round-trip form, and its digest. Two processes agree on a run
// iff their canonical texts (so their digests) are equal, byte for byte: any change to what this
// writes changes every digest and breaks runs between builds (tests/common/scenario_test.cpp).
#include <algorithm>
#include <cstdio>
#include <sstream>

#include <toml++/toml.h>

#include "hil/scenario/scenario.hpp"
#include "scenario_params.hpp"

namespace hil::common {
namespace {

using namespace scenario_detail;

void append_disturbances(std::ostringstream& out, const char* key,
                         const std::vector<plant::DisturbanceComponent>& list) {
  for (const auto& c : list) {
    out << "\n[[" << key << "]]\n";
    if (const char* kind = name_of(c.kind, kDisturbanceKindNames, nullptr)) {
      out << "kind = \"" << kind << "\"\n";
    }
    out << "amplitude = " << format_real(c.amplitude)
        << "\nfrequency_radps = " << format_real(c.frequency_radps)
        << "\nphase_rad = " << format_real(c.phase_rad)
        << "\nstart_time_s = " << format_real(c.start_time_s)
        << "\nbandwidth_hz = " << format_real(c.bandwidth_hz) << "\nseed = " << c.seed
        << "\nnoise_components = " << c.noise_components << "\n";
  }
}

std::string toml_quoted(const std::string& text) {
  std::ostringstream out;
  out << toml::value<std::string>(text);
  return out.str();
}

}  // namespace

std::string to_toml(const Scenario& scenario) {
  Scenario& s =
      const_cast<Scenario&>(scenario);  // the accessors hand out references; nothing is written
  auto table_of = [](const std::string& key) { return key.substr(0, key.rfind('.')); };
  auto leaf_of = [](const std::string& key) { return key.substr(key.rfind('.') + 1); };
  // Tables in the order of the parameter table, with [actuator] and [controller] before their
  // parts.
  std::vector<std::string> tables;
  auto add_table = [&](const std::string& table) {
    if (std::find(tables.begin(), tables.end(), table) == tables.end()) tables.push_back(table);
  };
  for (const auto& p : real_params()) {
    const std::string table = table_of(p.key);
    if (table.rfind("actuator.", 0) == 0) add_table("actuator");
    if (table.rfind("controller.", 0) == 0) add_table("controller");
    add_table(table);
  }
  std::ostringstream out;
  out << "# Canonical scenario: every parameter explicit (hil-sim --list-params documents them).\n";
  out << "name = " << toml_quoted(s.name) << "\ndescription = " << toml_quoted(s.description)
      << "\n";
  for (const auto& table : tables) {
    out << "\n[" << table << "]\n";
    if (table == "aircraft") {
      out << "preset = \"stevens-medium-transport\"\nelevator_sign = \""
          << (s.aircraft.elevator_sign == plant::ElevatorSign::kNoseUpPositive ? kElevatorSigns[0]
                                                                               : kElevatorSigns[1])
          << "\"\n";
    } else if (table == "actuator") {
      out << "chain = [";
      for (std::size_t i = 0; i < s.actuator_chain.size(); ++i) {
        out << (i != 0u ? ", " : "") << toml_quoted(s.actuator_chain[i]);
      }
      out << "]\n";
    } else if (table == "controller") {
      out << "law = " << toml_quoted(s.law) << "\n";
    } else if (table == "controller.cfdsc") {
      out << "inverse = " << toml_quoted(kInverses[static_cast<std::size_t>(s.cfdsc.inverse)])
          << "\n";
    }
    for (const auto& p : bool_params()) {
      if (table_of(p.key) == table)
        out << leaf_of(p.key) << " = " << (p.ref(s) ? "true" : "false") << "\n";
    }
    for (const auto& p : int_params()) {
      if (table_of(p.key) == table) out << leaf_of(p.key) << " = " << p.ref(s) << "\n";
    }
    for (const auto& p : real_params()) {
      if (table_of(p.key) == table)
        out << leaf_of(p.key) << " = " << format_real(p.ref(s) / p.scale) << "\n";
    }
  }
  append_disturbances(out, "disturbance.d_w", s.d_w);
  append_disturbances(out, "disturbance.d_n", s.d_n);
  return out.str();
}

std::string scenario_digest(const Scenario& scenario) {
  std::uint64_t hash = 1469598103934665603ULL;
  for (const unsigned char c : to_toml(scenario)) {
    hash ^= c;
    hash *= 1099511628211ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(hash));
  return buffer;
}

}  // namespace hil::common
