#include "hil/controller/factory.hpp"

#include <stdexcept>
#include <string>

namespace hil::controller {

std::unique_ptr<Controller> make_controller(std::string_view law, const DscParams& dsc,
                                            const PidParams& pid) {
  if (law == "scheme1") return std::make_unique<AdaptiveDscNussbaum>(dsc);
  if (law == "scheme2") return std::make_unique<AdaptiveDscKnownGain>(dsc);
  if (law == "pid") return std::make_unique<PitchCascadePid>(pid);
  throw std::invalid_argument("make_controller: unknown control law '" + std::string(law) +
                              "' (expected \"scheme1\", \"scheme2\" or \"pid\")");
}

}  // namespace hil::controller
