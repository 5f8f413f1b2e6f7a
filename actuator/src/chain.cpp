#include "hil/actuator/chain.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace hil::actuator {

void Chain::add(std::unique_ptr<Stage> stage) {
  if (!stage) throw std::invalid_argument("Chain::add: stage must not be null");
  stages_.push_back(std::move(stage));
}

double Chain::step(double u_rad, double t_s, double dt_s) {
  double signal = u_rad;
  for (const auto& stage : stages_) signal = stage->step(signal, t_s, dt_s);
  return signal;
}

void Chain::reset() {
  for (const auto& stage : stages_) stage->reset();
}

std::uint32_t Chain::status() const {
  std::uint32_t bits = 0;
  for (const auto& stage : stages_) bits |= stage->status();
  return bits;
}

const Stage& Chain::stage(std::size_t index) const {
  if (index >= stages_.size()) {
    throw std::out_of_range("Chain::stage: index " + std::to_string(index) + " >= size " +
                            std::to_string(stages_.size()));
  }
  return *stages_[index];
}

}  // namespace hil::actuator
