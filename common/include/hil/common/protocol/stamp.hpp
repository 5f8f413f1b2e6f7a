// The checks of a per-step sample's stamp (docs/lockstep.md, "Checks on every sample"), without
// DDS: the Fast DDS participants, the recorder and the Cyclone plant judge a stamp with these same
// functions, so a stamp means the same to every participant whatever DDS it is built on. Pure: no
// DDS, no clock, no threads.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "hil/common/trust.hpp"

namespace hil::common::protocol {

// The fields of a StepStamp (idl/hil/StepStamp.idl): the run, the step k and t_k = k dt in ns. Each
// DDS binding copies its own generated type into this.
struct Stamp {
  std::uint64_t run_id = 0;
  std::uint64_t step = 0;
  std::int64_t t_ns = 0;
};

// What is wrong with a stamp, if anything. The words are built only when asked (why()): a flood of
// bad samples costs a comparison each, and only the first of its kind is logged in full.
class StampVerdict {
 public:
  enum class Kind : std::uint8_t {
    kAccepted,
    kOtherRun,      // the run id is not this run's
    kWrongStep,     // not the step being computed
    kNotStepTime,   // t_ns is not step x dt
    kNotNewer,      // a rig's sample not newer than the last one used
    kOutsideQueue,  // queue ahead: beyond the queue's depth, behind the next step, or repeated
  };

  static StampVerdict accepted() { return StampVerdict(Kind::kAccepted, 0, 0, 0); }
  static StampVerdict other_run(std::uint64_t got, std::uint64_t expected) {
    return StampVerdict(Kind::kOtherRun, got, expected, 0);
  }
  static StampVerdict wrong_step(std::uint64_t got, std::uint64_t expected) {
    return StampVerdict(Kind::kWrongStep, got, expected, 0);
  }
  static StampVerdict not_step_time(std::int64_t t_ns) {
    return StampVerdict(Kind::kNotStepTime, static_cast<std::uint64_t>(t_ns), 0, 0);
  }
  static StampVerdict not_newer(std::uint64_t got, std::uint64_t last) {
    return StampVerdict(Kind::kNotNewer, got, last, 0);
  }
  static StampVerdict outside_queue(std::uint64_t got, std::uint64_t next, std::uint64_t end) {
    return StampVerdict(Kind::kOutsideQueue, got, next, end);
  }

  bool ok() const { return kind_ == Kind::kAccepted; }
  Kind kind() const { return kind_; }
  // The reason it is counted under (ParticipantStatus.rejected_by_reason).
  RejectReason reason() const;
  // The words of the log line: "run 7, expected 9", "step 12, expected 11", ...
  std::string why() const;
  // A wrong step from a writer already past the one expected (got > expected).
  bool writer_ahead() const { return kind_ == Kind::kWrongStep && got_ > expected_; }
  std::uint64_t got() const { return got_; }
  std::uint64_t expected() const { return expected_; }

 private:
  StampVerdict(Kind kind, std::uint64_t got, std::uint64_t expected, std::uint64_t end)
      : kind_(kind), got_(got), expected_(expected), end_(end) {}
  Kind kind_;
  std::uint64_t got_;
  std::uint64_t expected_;
  std::uint64_t end_;
};

// A stamp of the barrier: this run's, the step `expected_step` if one is given (the step being
// computed), and t_ns = step x dt exactly (integer ns, never accumulated).
StampVerdict check_barrier_stamp(const Stamp& stamp, std::uint64_t run_id, std::int64_t dt_ns,
                                 std::optional<std::uint64_t> expected_step);
// A free-running rig's stamp: this run's, and newer than `last_step` if there was one; its t_ns is
// the rig's own clock and is not checked against step x dt.
StampVerdict check_rig_stamp(const Stamp& stamp, std::uint64_t run_id,
                             std::optional<std::uint64_t> last_step);

// The message of a step lost in real time: the topic's own writer is already past the step this
// participant waits for, so its history (depth `depth`) dropped it while this participant was
// behind. Waiting would end only at the step timeout; the run fails with this instead.
std::string lost_step_message(const char* topic, std::uint64_t expected, std::uint64_t writer_at,
                              std::int32_t depth);

}  // namespace hil::common::protocol
