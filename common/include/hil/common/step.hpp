// What every stepping process shares about a step, header-only and without DDS, so the in-process
// runner (hil-sim), the nodes, the recorder and the Cyclone plant compute it identically (the
// distributed run equals hil-sim bit for bit, docs/lockstep.md "One step").
#pragma once

#include <cstdint>
#include <deque>

namespace hil::common {

// t_k in seconds from integer nanoseconds: k dt_ns is exact, and one conversion everywhere keeps
// every process's t_k the same double.
inline double step_time_s(std::uint64_t step, std::int64_t dt_ns) {
  return static_cast<double>(static_cast<std::int64_t>(step) * dt_ns) * 1e-9;
}

// A link with a delay of N steps (run.command_delay_steps, run.output_delay_steps,
// docs/actuator.md): what goes in at step k comes out at step k + N; before step N it gives 0.
// hil-sim and the actuator node both use it, so the in-process and the distributed runs delay
// identically.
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

}  // namespace hil::common
