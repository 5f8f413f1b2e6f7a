// The names of an enum's values as a table, for the to_string functions of the testbench (one
// {value, name} entry a value instead of a switch a function) and for parsing the names back.
#pragma once

#include <cstddef>
#include <string_view>
#include <type_traits>

namespace hil::common {

template <typename Enum, typename Name = const char*>
struct EnumName {
  Enum value;
  Name name;
};

// The name `table` gives `value`, or `unknown` if it has none (a value cast from a bad integer).
template <typename Enum, typename Name, std::size_t N>
constexpr Name name_of(Enum value, const EnumName<Enum, Name> (&table)[N],
                       std::common_type_t<Name> unknown) {
  for (const auto& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return unknown;
}

// The value `table` names `name`, or `unknown` if it names none.
template <typename Enum, typename Name, std::size_t N>
constexpr Enum value_of(std::string_view name, const EnumName<Enum, Name> (&table)[N],
                        std::common_type_t<Enum> unknown) {
  for (const auto& entry : table) {
    if (name == entry.name) return entry.value;
  }
  return unknown;
}

}  // namespace hil::common
