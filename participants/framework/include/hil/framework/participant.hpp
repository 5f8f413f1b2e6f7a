// The participant framework: what a participant of a run is, and the one host that runs every kind
// of it over Fast DDS (docs/lockstep.md "The node interface", docs/architecture.md "Adding a
// participant"). The shape of ros2_control's SystemInterface (read / update / write behind one
// controller manager) and of SIL Kit's step handler (the time service owns the barrier and calls
// one handler per step).
//
// A participant declares its input and output sample types (contract topics,
// hil/framework/contract.hpp), a validity check of its input, and its computation; nothing else.
// Everything about the protocol is the host's: the reader and writers, the stamps, the
// acknowledgements, the step modes (barrier, grant window, queue ahead, a free-running producer,
// free-running itself on its own clock), ticks, the peer check, writer pinning, watchdogs, the
// mock-rig faults and the safe state at the end.
//
// Two kinds, as in Drake's systems framework:
//   FeedthroughParticipant<In, Out...>  y_k = g(k, u_k): outputs of step k from the input of step k
//                                       (the controller, the actuator). Optional safe_state(): the
//                                       sample sent last, however the run ends.
//   StatefulParticipant<In, Out>        y_k = h(x_k), x_{k+1} = f(k, x_k, u_k): the output of step
//                                       k is the state before u_k is applied (the plant: state 0
//                                       goes out on tick 0, step k publishes state k+1).
// A step that cannot go on (the plant diverged) throws StepFailed: the host stops the input and
// fails the run with its message. A step runs in a DDS listener thread (or the rig's own thread):
// the host catches whatever it throws.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>

namespace hil::common {

// Thrown by a participant's step when the run cannot go on: its message fails the run.
class StepFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A participant's last sample of the run (the actuator's safe command) and what it is, for the log
// ("neutral", "last delta held"). The host stamps it with the step after the last one computed.
template <class Sample>
struct SafeState {
  Sample sample;
  std::string what;
};

template <class In, class... Out>
class FeedthroughParticipant {
 public:
  static_assert(sizeof...(Out) >= 1, "a participant has at least one output");
  using Input = In;
  using Outputs = std::tuple<Out...>;
  using SafeSample = std::tuple_element_t<0, Outputs>;
  static constexpr bool kStateful = false;

  virtual ~FeedthroughParticipant() = default;
  // "" if the input's values can be used, else why not (the sample is rejected with that reason).
  virtual std::string invalid(const In& /*input*/) const { return ""; }
  // The outputs of step k from the input stamped k (the host stamps them).
  virtual Outputs step(std::uint64_t k, const In& input) = 0;
  // The sample to send last, however the run ends; none by default.
  virtual std::optional<SafeState<SafeSample>> safe_state() { return std::nullopt; }
};

template <class In, class Out>
class StatefulParticipant {
 public:
  using Input = In;
  using Outputs = std::tuple<Out>;
  static constexpr bool kStateful = true;

  virtual ~StatefulParticipant() = default;
  virtual std::string invalid(const In& /*input*/) const { return ""; }
  // y_k from the present state x_k (the host stamps it k).
  virtual Out output(std::uint64_t k) = 0;
  // x_k -> x_{k+1} over [t_k, t_k + dt] with u_k held.
  virtual void update(std::uint64_t k, const In& input) = 0;
};

}  // namespace hil::common
