#include "hil/monitor/format.hpp"

#include <spdlog/fmt/fmt.h>

#include "hil/common/enum_names.hpp"
#include "hil/framework/node.hpp"

namespace hil::monitor {
namespace {
constexpr double kDegPerRad = 57.29577951308232;
std::string angle(const char* name, double rad) {
  return fmt::format("{} {:+.6f} rad ({:+.3f} deg)", name, rad, rad * kDegPerRad);
}
const char* tick_kind(hil::TickKind kind) {
  static constexpr common::EnumName<hil::TickKind> kNames[] = {{hil::TICK_STEP, "STEP"},
                                                               {hil::TICK_PAUSE, "PAUSE"},
                                                               {hil::TICK_RESUME, "RESUME"},
                                                               {hil::TICK_STOP, "STOP"}};
  return common::name_of(kind, kNames, "?");
}
}  // namespace

const char* mode_name(hil::ParticipationMode mode) {
  return mode == hil::MODE_FREE_RUNNING ? "free-running" : "lockstep";
}

std::string format(const hil::StepStamp& stamp) {
  return fmt::format("run {:016x} step {} t {:.6f} s", stamp.run_id(), stamp.step(),
                     static_cast<double>(stamp.t_ns()) * 1e-9);
}

std::string format(const hil::PlantState& s) {
  return fmt::format("{}  {}  {}  q {:+.6f} rad/s  {}  d_w {:+.3e} rad/s  d_n {:+.3e} rad/s^2",
                     format(s.stamp()), angle("gamma", s.gamma_rad()),
                     angle("theta", s.theta_rad()), s.q_radps(), angle("alpha", s.alpha_rad()),
                     s.d_w_radps(), s.d_n_radps2());
}

std::string format(const hil::ActuatorCommand& s) {
  return fmt::format("{}  {}  guard 0x{:x}", format(s.stamp()), angle("u", s.u_rad()),
                     s.guard_flags());
}

std::string format(const hil::ActuatorOutput& s) {
  return fmt::format("{}  {}  {}  status 0x{:x}", format(s.stamp()), angle("delta", s.delta_rad()),
                     angle("u", s.u_rad()), s.status());
}

std::string format(const hil::Reference& s) {
  return fmt::format("{}  {}  gamma_d' {:+.6f} rad/s  gamma_d'' {:+.6f} rad/s^2", format(s.stamp()),
                     angle("gamma_d", s.gamma_d_rad()), s.gamma_d_dot_radps(),
                     s.gamma_d_ddot_radps2());
}

std::string format(const hil::ControllerDiagnostics& s) {
  return fmt::format("{}  {}  {}  {}  zeta {:+.4f}  N(zeta) {:+.4f}  guard 0x{:x}  compute {} ns",
                     format(s.stamp()), angle("gamma_d", s.gamma_d_rad()), angle("e1", s.e1_rad()),
                     angle("u", s.u_rad()), s.zeta(), s.nussbaum(), s.guard_flags(),
                     s.compute_ns());
}

std::string format(const hil::ClockTick& s) {
  return fmt::format("{}  {}  dt {} ns{}", format(s.stamp()), tick_kind(s.kind()), s.dt_ns(),
                     s.abort() ? "  ABORT" : "");
}

std::string format(const hil::StepAck& s) {
  return fmt::format("{}  {}  compute {} ns  {}", format(s.stamp()), s.participant().to_string(),
                     s.compute_ns(), s.ok() ? "ok" : "FAILED");
}

std::string format(const hil::ParticipantStatus& s) {
  std::string out = fmt::format(
      "{} on {} pid {}  {}  {}  run {:016x}  last step {}  heartbeat {}  overruns {}  rejected {}",
      s.participant().to_string(), s.host().to_string(), s.pid(),
      common::lifecycle_state_name(s.state()), mode_name(s.mode()), s.run_id(), s.last_step(),
      s.heartbeat(), s.overruns(), s.rejected_samples());
  if (!s.message().to_string().empty()) out += "  message: " + s.message().to_string();
  return out;
}

std::string format(const hil::RunConfig& s) {
  std::string required;
  for (const auto& name : s.required())
    required += (required.empty() ? "" : ",") + name.to_string();
  return fmt::format("run {:016x}  scenario {} ({})  dt {} ns  {} steps  {}  required {}",
                     s.run_id(), s.scenario_name().to_string(), s.scenario_digest().to_string(),
                     s.dt_ns(), s.steps(),
                     s.mode() == hil::CLOCK_MODE_REALTIME ? "realtime" : "lockstep", required);
}

}  // namespace hil::monitor
