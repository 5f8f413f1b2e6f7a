#include "hil/framework/step_input.hpp"

namespace hil::common {

StepMode step_mode(const NodeRuntime& runtime, const std::string& self, const std::string& producer,
                   bool joins_ticks) {
  return protocol::step_mode(
      [&runtime](const std::string& name) { return runtime.free_running(name); }, self, producer,
      joins_ticks);
}

}  // namespace hil::common
