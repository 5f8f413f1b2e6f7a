// hil-rig-check's judgement (judge.hpp): the context the items are judged in (the run as
// hil-rig-check saw it), the helpers they word their reasons with, item 10 (the run) and judge(),
// which runs the ten items (judge_parts.hpp lists where each is).
#include "judge.hpp"

#include <cmath>

#include <spdlog/fmt/fmt.h>

#include "hil/common/enum_names.hpp"
#include "hil/framework/node.hpp"
#include "judge_parts.hpp"

namespace hil::rig_check {

const char* to_string(Result result) {
  static constexpr hil::common::EnumName<Result> kNames[] = {
      {Result::kPass, "PASS"}, {Result::kFail, "FAIL"}, {Result::kSkip, "SKIP"}};
  return hil::common::name_of(result, kNames, "?");
}

std::vector<std::string> consumers_of(Role role) {
  namespace names = hil::common::names;
  switch (role) {
    case Role::kPlant:
      return {names::kController, names::kRecorder};
    case Role::kActuator:
      return {names::kPlant, names::kRecorder};
    case Role::kController:
      return {names::kActuator, names::kRecorder};
  }
  return {};
}

namespace judging {

std::string ms(std::int64_t ns) {
  const double value = static_cast<double>(ns) * 1e-6;
  return std::fabs(value) < 10.0 ? fmt::format("{:.1f} ms", value)
                                 : fmt::format("{:.0f} ms", value);
}

std::string lease_text(std::int64_t lease_ns) {
  return lease_ns < 0 ? std::string("infinite") : ms(lease_ns);
}

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const auto& part : parts) out += (out.empty() ? "" : separator) + part;
  return out;
}

const char* state_name(hil::LifecycleState state) {
  return hil::common::lifecycle_state_name(state);
}

const char* mode_name(hil::ParticipationMode mode) {
  return mode == hil::MODE_FREE_RUNNING ? "MODE_FREE_RUNNING" : "MODE_LOCKSTEP";
}

Context::Context(const CheckSetup& s, const Observation& o, const ProcessFacts& p,
                 const FreezeFacts& f, const RunFacts& r)
    : setup(s), seen(o), process(p), freeze(f), run(r), role(role_name(s.role)) {
  run_id = o.config ? o.config->run_id : 0;
  dt_ns = o.config && o.config->dt_ns > 0 ? o.config->dt_ns : s.dt_ns;
  steps = o.config ? o.config->steps : s.steps;
  for (const auto& t : o.control) {
    if (run_id != 0 && t.run_id != run_id) continue;
    if (t.kind == hil::TICK_STEP && t.step == 0 && tick0_ns == 0) {
      tick0_ns = t.arrival_ns;
      tick0_wall_ns = t.wall_time_ns;
    }
    if (t.kind == hil::TICK_STOP && !stop_seen) {
      stop_seen = true;
      stop_ns = t.arrival_ns;
      stop_step = t.step;
      stop_abort = t.abort;
    }
  }
  const auto& m = r.metrics;
  const std::uint64_t recorded = r.metrics_found && m.contains("steps") && m["steps"].is_number()
                                     ? m["steps"].get<std::uint64_t>()
                                     : 0;
  started = tick0_ns != 0 || recorded > 0 || r.rows > 0;
  const bool complete = r.metrics_found && m.value("complete", false);
  completed = complete && r.hil_run_exit == 0;
  if (!completed) {
    if (r.metrics_found && m.contains("end_reason") && m["end_reason"].is_string() &&
        m["end_reason"].get<std::string>() != "completed") {
      failure = m["end_reason"].get<std::string>();
      if (failure.rfind("failed: ", 0) == 0) failure.erase(0, 8);
    } else if (!r.hil_run_error.empty()) {
      failure = r.hil_run_error;
    } else if (r.hil_run_exit < 0) {
      failure = "hil-run did not exit";
    } else {
      failure = "hil-run exit " + std::to_string(r.hil_run_exit) +
                (r.metrics_found ? "" : ", no metrics.json");
    }
  }
  // The participant under test: the process that took this run (else the first one seen).
  for (const auto& st : o.role_status) {
    if (run_id != 0 && st.run_id == run_id) {
      pid = st.pid;
      break;
    }
  }
  if (pid == 0 && !o.role_status.empty()) pid = o.role_status.front().pid;
  for (const auto& st : o.role_status) {
    if (st.pid == pid) {
      mine.push_back(&st);
      if (final_status == nullptr && (run_id == 0 || st.run_id == run_id || st.run_id == 0) &&
          (st.state == hil::STATE_FINISHED || st.state == hil::STATE_ERROR)) {
        final_status = &st;
      }
    } else {
      other_pids.insert(st.pid);
    }
  }
}

Item make(int number, const char* key) {
  Item item;
  item.number = number;
  item.key = key;
  return item;
}
Item& pass(Item& item, std::string reason) {
  item.result = Result::kPass;
  item.reason = std::move(reason);
  return item;
}
Item& fail(Item& item, std::string reason) {
  item.result = Result::kFail;
  item.reason = std::move(reason);
  return item;
}
Item& skip(Item& item, std::string reason) {
  item.result = Result::kSkip;
  item.reason = std::move(reason);
  return item;
}

// 10. run --------------------------------------------------------------------------------------
Item run_item(const Context& c) {
  Item item = make(10, "run");
  const auto& m = c.run.metrics;
  item.numbers["hil_run_exit"] = c.run.hil_run_exit;
  if (c.run.metrics_found) {
    item.numbers["complete"] = m.value("complete", false);
    item.numbers["steps"] = m.value("steps", nlohmann::json(nullptr));
    item.numbers["end_reason"] = m.value("end_reason", nlohmann::json(nullptr));
  }
  if (!c.completed) return fail(item, "the run failed: " + c.failure);
  std::string text = fmt::format("hil-run exit 0, metrics.json complete, {} steps",
                                 m.value("steps", nlohmann::json(0)).dump());
  if (m.contains("tracking_rms_deg") && m["tracking_rms_deg"].is_number()) {
    text += fmt::format(", tracking RMS {:.4g} deg", m["tracking_rms_deg"].get<double>());
  }
  if (m.contains("warnings") && m["warnings"].is_array() && !m["warnings"].empty()) {
    std::vector<std::string> w;
    for (const auto& x : m["warnings"]) w.push_back(x.get<std::string>());
    text += "; hil-run warned: " + join(w, "; ");
  }
  return pass(item, text);
}

}  // namespace judging

std::vector<Item> judge(const CheckSetup& setup, const Observation& seen,
                        const ProcessFacts& process, const FreezeFacts& freeze,
                        const RunFacts& run) {
  using namespace judging;
  const Context c(setup, seen, process, freeze, run);
  return {discovery(c), heartbeat(c), qos(c),         stamps(c),     ranges(c),
          rate(c),      stop(c),      stale_input(c), safe_state(c), run_item(c)};
}

}  // namespace hil::rig_check
