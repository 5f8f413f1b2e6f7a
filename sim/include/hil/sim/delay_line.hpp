// A link with a delay of N steps (DESIGN "optional per-link delay"): what goes in at step k comes
// out at step k + N; before step N it gives 0. Used by hil-sim and by the actuator node, so the
// in-process and the distributed runs delay identically.
#pragma once

#include <deque>

namespace hil::sim {

class DelayLine {
 public:
  explicit DelayLine(int delay_steps) : buffer_(static_cast<std::size_t>(delay_steps), 0.0) {}
  double pass(double value) {
    if (buffer_.empty()) return value;
    buffer_.push_back(value);
    const double out = buffer_.front();
    buffer_.pop_front();
    return out;
  }

 private:
  std::deque<double> buffer_;
};

}  // namespace hil::sim
