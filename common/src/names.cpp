#include "hil/common/names.hpp"

#include <cctype>

namespace hil::common {

std::string names::check(const std::string& name) {
  if (name.empty() || name.size() > 31) return "a participant name has 1 to 31 characters";
  for (const char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_' && c != '-' && c != '.') {
      return "participant name '" + name + "': letters, digits, '_', '-' and '.' only";
    }
  }
  return "";
}

const char* names::producer_of(const std::string& role) {
  if (role == kPlant) return kActuator;
  if (role == kActuator) return kController;
  if (role == kController) return kPlant;
  return "";
}

}  // namespace hil::common
