#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "hil/actuator/stages.hpp"

namespace hil::actuator {

// The configured actuator: stages applied in the order they were added,
//   delta = stage_n( ... stage_2(stage_1(u)) ... ),
// each stepped once per control step with the same t and dt. An empty chain is the identity
// (delta = u). Move-only (it owns its stages).
class Chain {
 public:
  // Appends a stage at the output end. Throws std::invalid_argument for a null stage.
  void add(std::unique_ptr<Stage> stage);
  double step(double u_rad, double t_s, double dt_s);
  void reset();
  // OR of the stages' StatusBit flags on the last step.
  std::uint32_t status() const;
  std::size_t size() const { return stages_.size(); }
  // Throws std::out_of_range for index >= size().
  const Stage& stage(std::size_t index) const;

 private:
  std::vector<std::unique_ptr<Stage>> stages_;
};

}  // namespace hil::actuator
