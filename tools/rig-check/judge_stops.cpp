// hil-rig-check's items 7 to 9 (docs/rig-check.md): the participant when something stops: the run
// (its own end), its input (the actuator frozen: a free-running plant), the actuator (its safe
// state: the plant).
#include <algorithm>
#include <cstdlib>
#include <set>

#include <spdlog/fmt/fmt.h>

#include "hil/framework/node.hpp"
#include "judge_parts.hpp"

namespace hil::rig_check::judging {

// 7. stop --------------------------------------------------------------------------------------
Item stop(const Context& c) {
  Item item = make(7, "stop");
  if (!c.started) return skip(item, "the run did not start");
  const std::int64_t end = c.end_ns();
  if (end == 0)
    return fail(item, "the end of the run was not seen (no TICK_STOP, hil-run did not exit)");
  const char* end_what =
      c.stop_seen ? (c.stop_abort ? "TICK_STOP (abort)" : "TICK_STOP") : "hil-run's exit";
  std::vector<std::string> problems, facts;
  std::int64_t ended_after = 0;
  if (c.final_status != nullptr) {
    ended_after = c.final_status->arrival_ns - end;
    facts.push_back(fmt::format("{} {} {} {}", state_name(c.final_status->state),
                                ms(std::llabs(ended_after)), ended_after >= 0 ? "after" : "before",
                                end_what));
    item.numbers["final_state"] = state_name(c.final_status->state);
    item.numbers["final_after_ms"] = static_cast<double>(ended_after) * 1e-6;
    if (c.completed && c.final_status->state != hil::STATE_FINISHED) {
      problems.push_back(fmt::format("it reported {} ({}) at the end of a completed run",
                                     state_name(c.final_status->state), c.final_status->message));
    }
  }
  bool gone = false;
  std::int64_t gone_after = 0;
  if (c.process.child_pid > 0 && c.process.exited) {
    gone = true;
    gone_after = c.process.exit_ns - end;
  } else if (c.process.child_pid <= 0 && c.process.gone_ns != 0) {
    gone = true;
    gone_after = c.process.gone_ns - end;
  }
  if (gone) {
    facts.push_back(fmt::format(
        "{} {} {} {}", c.process.child_pid > 0 ? c.process.exit_text : std::string("gone"),
        ms(std::llabs(gone_after)), gone_after >= 0 ? "after" : "before", end_what));
    item.numbers["exit_after_ms"] = static_cast<double>(gone_after) * 1e-6;
  }
  // Its end (FINISHED or ERROR, or its exit) within 2 s of the run's end; before it counts too
  // (a participant that failed the run ends first).
  const bool ended_in_time = (c.final_status != nullptr && ended_after <= kFinishWithinNs) ||
                             (gone && gone_after <= kFinishWithinNs);
  if (!ended_in_time) {
    problems.push_back(c.final_status == nullptr && !gone
                           ? "neither its end (FINISHED, ERROR) nor its exit was seen"
                           : "it did not report its end (or exit) within 2 s");
  }
  if (c.process.child_pid > 0) {
    const int expected = c.completed ? 0 : 1;
    item.numbers["exit_status"] = c.process.exit_status;
    if (!c.process.exited) {
      problems.push_back("the command had not exited 5 s after the end");
    } else {
      if (gone_after > kExitWithinNs) problems.push_back("it exited later than 5 s after the end");
      if (c.process.exit_status != expected) {
        problems.push_back(fmt::format("{}, expected exit {} ({})", c.process.exit_text, expected,
                                       c.completed ? "a completed run" : "a failed run"));
      }
    }
  }
  const std::string summary = join(facts, ", ") + (c.completed ? "" : " (" + c.run_text() + ")");
  if (!problems.empty()) return fail(item, join(problems, "; ") + ": " + summary);
  return pass(item, summary);
}

// 8. stale input (free-running plant) ----------------------------------------------------------
Item stale_input(const Context& c) {
  Item item = make(8, "stale_input");
  if (c.setup.role != Role::kPlant || !c.setup.free_running) {
    return skip(item, "only for a free-running plant (its input, the actuator, is frozen)");
  }
  const FreezeFacts& f = c.freeze;
  if (!f.done) return skip(item, "the freeze was not done: " + f.not_done);
  item.numbers["actuator_pid"] = f.actuator_pid;
  item.numbers["freeze_ms"] = static_cast<double>(f.cont_ns - f.stop_ns) * 1e-6;
  std::set<std::uint64_t> during;
  for (const auto* d : c.samples(0)) {
    if (d->arrival_ns >= f.stop_ns && d->arrival_ns <= f.cont_ns &&
        static_cast<std::int64_t>(d->step) > f.step_at_stop) {
      during.insert(d->step);
    }
  }
  std::uint64_t fresh = 0;
  for (const auto t : c.seen.input_arrivals) {
    if (t > f.cont_ns) ++fresh;
  }
  item.numbers["steps_during_freeze"] = during.size();
  item.numbers["outputs_after_freeze"] = fresh;
  item.numbers["lag_at_freeze"] = f.lag_at_stop;
  std::string text = fmt::format(
      "actuator pid {} stopped for {} ({} periods behind the clock then): {} new steps published "
      "during it{}",
      f.actuator_pid, ms(f.cont_ns - f.stop_ns), f.lag_at_stop, during.size(),
      during.empty() ? "" : fmt::format(" ({} .. {})", *during.begin(), *during.rbegin()));
  if (during.empty() && f.lost_at_cont > f.lost_at_stop) {
    return skip(item, text + fmt::format(": not judged, this observer lost {} of its samples then",
                                         f.lost_at_cont - f.lost_at_stop));
  }
  // Fresh input used again: its own input watchdog (stale_inputs over input_age.count, the periods
  // that used an input) after the actuator came back, from 300 ms after SIGCONT to its last status
  // of the run.
  const StatusRecord *before = nullptr, *after = nullptr, *settled = nullptr, *end = nullptr;
  for (const auto* st : c.mine) {
    if (st->run_id != c.run_id) continue;
    if (st->arrival_ns <= f.stop_ns) before = st;
    if (after == nullptr && st->arrival_ns >= f.cont_ns + 100 * kMs) after = st;
    if (settled == nullptr && st->arrival_ns >= f.cont_ns + 300 * kMs) settled = st;
    if (st->state == hil::STATE_RUNNING) end = st;
  }
  if (during.empty()) {
    // Its own missed deadlines over the freeze tell a held-up period loop (a write that waited on
    // the stopped process, its CPU taken) from one that waits for its input (none counted).
    std::string why = ": it stopped publishing while its input was frozen";
    if (before != nullptr && after != nullptr) {
      const std::uint64_t missed = after->overruns - before->overruns;
      item.numbers["missed_during_freeze"] = missed;
      const std::int64_t periods = (f.cont_ns - f.stop_ns) / std::max<std::int64_t>(1, c.dt_ns);
      why += fmt::format(" (its own status counted {} missed deadlines over it{})", missed,
                         2 * static_cast<std::int64_t>(missed) >= periods
                             ? ": its period loop itself was held up, it was not waiting for input"
                             : "");
    }
    return fail(item, text + why);
  }
  if (before != nullptr && after != nullptr) {
    item.numbers["stale_during_freeze"] = after->stale_inputs - before->stale_inputs;
    text += fmt::format("; its watchdog counted {} stale periods over the freeze",
                        after->stale_inputs - before->stale_inputs);
  }
  if (fresh == 0)
    return skip(item, text +
                          "; the actuator published nothing after SIGCONT: fresh-input "
                          "use not judged");
  text += fmt::format("; {} actuator outputs after SIGCONT", fresh);
  if (!c.completed)
    return fail(item, text + "; the run did not complete after the freeze (item 10)");
  if (end == nullptr || end->input_max_age_ns <= 0) {
    return pass(item, text +
                          "; the run completed; that it used the fresh input again is not "
                          "observable: its status reports no input watchdog (input_max_age_ns 0)");
  }
  if (settled == nullptr || settled == end || end->input_age_count <= settled->input_age_count) {
    return pass(item, text +
                          "; the run completed; fresh-input use not judged: no status of it "
                          "300 ms or more after SIGCONT while it ran");
  }
  const std::uint64_t used = end->input_age_count - settled->input_age_count;
  const std::uint64_t stale = end->stale_inputs - settled->stale_inputs;
  item.numbers["periods_after"] = used;
  item.numbers["stale_after"] = stale;
  text +=
      fmt::format("; from 300 ms after SIGCONT: {} of {} periods on a stale input (older than {})",
                  stale, used, ms(end->input_max_age_ns));
  if (2 * stale > used) return fail(item, text + ": it did not take up the fresh input");
  return pass(item, text + "; the run completed");
}

// 9. safe state (plant) ------------------------------------------------------------------------
Item safe_state(const Context& c) {
  Item item = make(9, "safe_state");
  if (c.setup.role != Role::kPlant)
    return skip(item, "only for the plant role (it reads hil/actuator/output)");
  if (!c.started) return skip(item, "the run did not start");
  const SafeSample* safe = nullptr;
  for (const auto& s : c.seen.safe_samples) {
    if (s.run_id == c.run_id) {
      safe = &s;
      break;
    }
  }
  std::string text;
  if (safe != nullptr) {
    text = fmt::format(
        "the actuator's safe-state sample (status 16) was published: delta {:.4g} "
        "deg as step {}{}",
        safe->delta_rad * 180.0 / 3.14159265358979323846, safe->step,
        c.stop_seen ? ", " + ms(safe->arrival_ns - c.stop_ns) + " after TICK_STOP" : std::string());
    item.numbers["delta_deg"] = safe->delta_rad * 180.0 / 3.14159265358979323846;
    item.numbers["step"] = safe->step;
  } else if (!c.run.actuator_safe_line.empty()) {
    text =
        "the safe-state sample was not seen by this best-effort observer; the actuator's log "
        "says: " +
        c.run.actuator_safe_line;
  } else {
    return fail(item, "no safe-state sample (ActuatorOutput status 16) of run " +
                          std::to_string(c.run_id) + " was seen, and the actuator's log has none");
  }
  if (c.final_status == nullptr) {
    return fail(item, text + "; but the participant never reported its end" +
                          (c.process.exited ? " (" + c.process.exit_text + ")" : std::string()));
  }
  const char* final_name = state_name(c.final_status->state);
  if (c.completed && c.final_status->state != hil::STATE_FINISHED) {
    return fail(item, text + "; it ended " + final_name + ": " + c.final_status->message);
  }
  if (c.process.exited && c.process.exit_status > 1) {
    return fail(item, text + "; it ended " + final_name + " but " + c.process.exit_text);
  }
  const std::string order =
      safe != nullptr
          ? fmt::format(" (its {} seen {} {} the sample)", final_name,
                        ms(std::llabs(c.final_status->arrival_ns - safe->arrival_ns)),
                        c.final_status->arrival_ns >= safe->arrival_ns ? "after" : "before")
          : std::string();
  return pass(item, text + "; the participant ran on to " + final_name + order +
                        (c.completed ? "" : " (" + c.run_text() + ")") +
                        "; whether it applied it is not seen");
}

}  // namespace hil::rig_check::judging
