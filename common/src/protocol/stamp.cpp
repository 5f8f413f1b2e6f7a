#include "hil/common/protocol/stamp.hpp"

namespace hil::common::protocol {

RejectReason StampVerdict::reason() const {
  return kind_ == Kind::kOtherRun ? RejectReason::kOtherRun : RejectReason::kStep;
}

std::string StampVerdict::why() const {
  switch (kind_) {
    case Kind::kAccepted:
      return "";
    case Kind::kOtherRun:
      return "run " + std::to_string(got_) + ", expected " + std::to_string(expected_);
    case Kind::kWrongStep:
      return "step " + std::to_string(got_) + ", expected " + std::to_string(expected_);
    case Kind::kNotStepTime:
      return "t_ns " + std::to_string(static_cast<std::int64_t>(got_)) + " is not step x dt";
    case Kind::kNotNewer:
      return "step " + std::to_string(got_) + " is not newer than " + std::to_string(expected_);
    case Kind::kOutsideQueue:
      return "step " + std::to_string(got_) + " outside [" + std::to_string(expected_) + ", " +
             std::to_string(end_) + ") or repeated";
  }
  return "";
}

StampVerdict check_barrier_stamp(const Stamp& stamp, std::uint64_t run_id, std::int64_t dt_ns,
                                 std::optional<std::uint64_t> expected_step) {
  if (stamp.run_id != run_id) return StampVerdict::other_run(stamp.run_id, run_id);
  if (expected_step && stamp.step != *expected_step) {
    return StampVerdict::wrong_step(stamp.step, *expected_step);
  }
  if (stamp.t_ns != static_cast<std::int64_t>(stamp.step) * dt_ns) {
    return StampVerdict::not_step_time(stamp.t_ns);
  }
  return StampVerdict::accepted();
}

StampVerdict check_rig_stamp(const Stamp& stamp, std::uint64_t run_id,
                             std::optional<std::uint64_t> last_step) {
  if (stamp.run_id != run_id) return StampVerdict::other_run(stamp.run_id, run_id);
  if (last_step && stamp.step <= *last_step) return StampVerdict::not_newer(stamp.step, *last_step);
  return StampVerdict::accepted();
}

std::string lost_step_message(const char* topic, std::uint64_t expected, std::uint64_t writer_at,
                              std::int32_t depth) {
  return std::string(topic) + " step " + std::to_string(expected) +
         " was lost: its writer is at step " + std::to_string(writer_at) + " (more than " +
         std::to_string(depth) + " samples behind in real time: the writer's history dropped it)";
}

}  // namespace hil::common::protocol
