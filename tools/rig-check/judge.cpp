#include "judge.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <spdlog/fmt/fmt.h>

#include "hil/framework/node.hpp"

namespace hil::rig_check {

const char* to_string(Result result) {
  switch (result) {
    case Result::kPass:
      return "PASS";
    case Result::kFail:
      return "FAIL";
    case Result::kSkip:
      return "SKIP";
  }
  return "?";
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

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kHeartbeatGapLimitNs = 500 * kMs;  // the clock's peer_lost
constexpr std::int64_t kFinishWithinNs = 2000 * kMs;
constexpr std::int64_t kExitWithinNs = 5000 * kMs;
constexpr std::int64_t kContractLeaseNs = 200 * kMs;  // docs/rig-integration.md "QoS"

std::string ms(std::int64_t ns) {
  const double value = static_cast<double>(ns) * 1e-6;
  return std::fabs(value) < 10.0 ? fmt::format("{:.1f} ms", value)
                                 : fmt::format("{:.0f} ms", value);
}

std::string lease_text(std::int64_t lease_ns) {
  return lease_ns < 0 ? std::string("infinite") : ms(lease_ns);
}

std::string join(const std::vector<std::string>& parts, const char* separator = ", ") {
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

// Everything the items share.
struct Context {
  const CheckSetup& setup;
  const Observation& seen;
  const ProcessFacts& process;
  const FreezeFacts& freeze;
  const RunFacts& run;
  std::string role;
  std::uint64_t run_id = 0;
  std::int64_t dt_ns = 0;
  std::uint64_t steps = 0;
  std::int64_t tick0_ns = 0;
  std::int64_t tick0_wall_ns = 0;  // the clock's CLOCK_MONOTONIC when it published tick 0
  bool stop_seen = false;
  std::int64_t stop_ns = 0;
  std::uint64_t stop_step = 0;
  bool stop_abort = false;
  bool started = false;
  bool completed = false;
  std::string failure;                         // why the run did not complete ("" if it did)
  long pid = 0;                                // the participant under test (its status's pid)
  std::vector<const StatusRecord*> mine;       // that pid's status samples, in arrival order
  std::set<long> other_pids;                   // other processes that published as the role
  const StatusRecord* final_status = nullptr;  // its first FINISHED or ERROR of this run

  Context(const CheckSetup& s, const Observation& o, const ProcessFacts& p, const FreezeFacts& f,
          const RunFacts& r)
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

  // The end of the run as hil-rig-check saw it: TICK_STOP, else hil-run's exit.
  std::int64_t end_ns() const { return stop_seen ? stop_ns : run.hil_run_exit_ns; }
  // Short: item 10 says why the run failed.
  std::string run_text() const {
    return completed ? std::string("the run completed") : std::string("the run failed, item 10");
  }
  // Data samples of this run of topic `topic` (safe-state samples excluded unless asked).
  std::vector<const DataRecord*> samples(std::uint8_t topic, bool with_safe = false) const {
    std::vector<const DataRecord*> out;
    for (const auto& d : seen.data) {
      if (d.topic == topic && (with_safe || !d.safe_state)) out.push_back(&d);
    }
    return out;
  }
};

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

// 1. discovery --------------------------------------------------------------------------------
Item discovery(const Context& c) {
  Item item = make(1, "discovery");
  if (c.mine.empty()) {
    std::string why = fmt::format("no ParticipantStatus with participant '{}' on {} (domain {})",
                                  c.role, hil::common::topics::kStatus, c.setup.domain);
    if (c.process.child_pid > 0) {
      std::string tail;  // its last lines, trimmed, on one line
      std::size_t at = 0;
      while (at < c.process.console_tail.size()) {
        std::size_t end = c.process.console_tail.find('\n', at);
        if (end == std::string::npos) end = c.process.console_tail.size();
        std::string line = c.process.console_tail.substr(at, end - at);
        line.erase(0, line.find_first_not_of(" \t"));
        line.erase(line.find_last_not_of(" \t\r") + 1);
        if (!line.empty()) tail += (tail.empty() ? "" : " | ") + line;
        at = end + 1;
      }
      why += " from the command (" +
             (c.process.exited ? c.process.exit_text : std::string("running")) +
             (tail.empty() ? "" : "; its last output: " + tail) + ")";
    } else {
      why += ": was it started, on this domain?";
    }
    return fail(item, why + (c.started ? "" : "; the run did not start (" + c.failure + ")"));
  }
  const StatusRecord& first = *c.mine.front();
  item.numbers["pid"] = first.pid;
  item.numbers["host"] = first.host;
  item.numbers["run_id"] = c.run_id;
  std::string who = fmt::format("{} pid {} on host {}", c.role, first.pid,
                                first.host.empty() ? std::string("''") : first.host);
  if (first.host.empty()) return fail(item, who + ": its status names no host");
  if (first.pid <= 0) return fail(item, who + ": its status names no valid pid");
  if (c.process.pid_checked && !c.process.pid_ok)
    return fail(item, who + ": " + c.process.pid_note);
  if (c.process.pid_checked) who += " (" + c.process.pid_note + ")";
  if (!c.other_pids.empty()) {
    std::vector<std::string> pids;
    for (const long p : c.other_pids) pids.push_back(std::to_string(p));
    who += "; other processes published as " + c.role + ": pid " + join(pids);
  }
  const StatusRecord* ready = nullptr;
  for (const auto* st : c.mine) {
    if (st->run_id == c.run_id && st->state == hil::STATE_READY) {
      ready = st;
      break;
    }
  }
  if (!c.started) {
    const StatusRecord& last = *c.mine.back();
    return fail(item,
                fmt::format("{}: the run did not start ({}); {}", who, c.failure,
                            ready != nullptr
                                ? "it was READY for run " + std::to_string(c.run_id)
                                : fmt::format("it never reported READY for run {} (last: {} "
                                              "run {}{}{})",
                                              c.run_id, state_name(last.state), last.run_id,
                                              last.message.empty() ? "" : ": ", last.message)));
  }
  // Its own lifecycle, in the order it published it (one writer: DDS keeps the order): never
  // READY again once RUNNING (a late READY that overwrote RUNNING froze rigs before ea698aa).
  bool running = false;
  for (const auto* st : c.mine) {
    if (st->run_id != c.run_id) continue;
    if (st->state == hil::STATE_RUNNING || st->state == hil::STATE_PAUSED) running = true;
    if (running && (st->state == hil::STATE_READY || st->state == hil::STATE_STARTING)) {
      return fail(item, fmt::format("{}: it reported {} for run {} after RUNNING", who,
                                    state_name(st->state), c.run_id));
    }
  }
  if (ready != nullptr && c.tick0_ns != 0) {
    // Before tick 0: by publication times where both clocks are this host's CLOCK_MONOTONIC (the
    // clock runs here; the participant too if its host is this one), else by arrival here (two
    // writers' samples can arrive in either order, so a few ms either way say nothing).
    const bool local = c.mine.front()->host == c.setup.local_host && ready->wall_time_ns > 0 &&
                       c.tick0_wall_ns > 0;
    const std::int64_t lead =
        local ? c.tick0_wall_ns - ready->wall_time_ns : c.tick0_ns - ready->arrival_ns;
    item.numbers["ready_before_tick0_ms"] = static_cast<double>(lead) * 1e-6;
    const std::string when = fmt::format(
        "READY for run {} {} {} tick 0 ({})", c.run_id, ms(std::llabs(lead)),
        lead >= 0 ? "before" : "after", local ? "published, by this host's clock" : "arrival here");
    if (lead >= 0 || (!local && lead > -5 * kMs)) return pass(item, who + ": " + when);
    return fail(item, who + ": " + when);
  }
  if (ready != nullptr)
    return pass(item, who + ": READY for run " + std::to_string(c.run_id) +
                          " (tick 0 not seen by this observer)");
  // Not seen, though the run started: the clock starts it only after every participant in the
  // barrier and every free-running rig is READY for it.
  return pass(item, who +
                        ": its READY was not seen by this best-effort observer, but the clock "
                        "started run " +
                        std::to_string(c.run_id) +
                        ", which it does only once this participant is READY for it");
}

// 2. heartbeat --------------------------------------------------------------------------------
Item heartbeat(const Context& c) {
  Item item = make(2, "heartbeat");
  if (c.mine.empty()) return skip(item, "no status seen (item 1)");
  // Strictly increasing over everything it published.
  for (std::size_t i = 1; i < c.mine.size(); ++i) {
    if (c.mine[i]->heartbeat <= c.mine[i - 1]->heartbeat) {
      return fail(item, fmt::format("heartbeat counter {} after {} (it must increase with every "
                                    "status sample)",
                                    c.mine[i]->heartbeat, c.mine[i - 1]->heartbeat));
    }
  }
  const hil::ParticipationMode expected =
      c.setup.free_running ? hil::MODE_FREE_RUNNING : hil::MODE_LOCKSTEP;
  for (const auto* st : c.mine) {
    if (st->run_id == c.run_id && c.run_id != 0 && st->mode != expected) {
      return fail(item, fmt::format("mode {} in its status for run {} ({}), expected {}",
                                    mode_name(st->mode), c.run_id, state_name(st->state),
                                    mode_name(expected)));
    }
  }
  if (!c.started) return skip(item, "the run did not start: no run to judge the heartbeat in");
  // The gaps between its status samples during the run, in its own clock (wall_time_ns) where it
  // gives one, else in arrival time; and from its last sample to the run's end.
  const std::int64_t from = c.tick0_ns != 0 ? c.tick0_ns : c.mine.front()->arrival_ns;
  const std::int64_t to = c.end_ns() != 0 ? c.end_ns() : c.mine.back()->arrival_ns;
  // A heartbeat that jumps by k says k - 1 of its samples in between were published but lost by
  // this best-effort observer: the gap it published with is the gap over k.
  std::int64_t max_gap = 0, max_raw_gap = 0;
  std::uint64_t during = 0, unseen = 0;
  for (std::size_t i = 1; i < c.mine.size(); ++i) {
    const StatusRecord& a = *c.mine[i - 1];
    const StatusRecord& b = *c.mine[i];
    if (b.arrival_ns < from || a.arrival_ns > to) continue;
    ++during;
    const std::int64_t gap = a.wall_time_ns > 0 && b.wall_time_ns > a.wall_time_ns
                                 ? b.wall_time_ns - a.wall_time_ns
                                 : b.arrival_ns - a.arrival_ns;
    const std::uint64_t jump = b.heartbeat - a.heartbeat;  // >= 1, checked above
    unseen += jump - 1;
    max_raw_gap = std::max(max_raw_gap, gap);
    max_gap = std::max(max_gap, gap / static_cast<std::int64_t>(jump));
  }
  const StatusRecord* last_before_end = nullptr;
  for (const auto* st : c.mine) {
    if (st->arrival_ns <= to) last_before_end = st;
  }
  if (last_before_end != nullptr && c.final_status == nullptr) {
    max_gap = std::max(max_gap, to - last_before_end->arrival_ns);  // it went silent
  }
  item.numbers["samples_during_run"] = during;
  item.numbers["max_gap_ms"] = static_cast<double>(max_gap) * 1e-6;
  item.numbers["max_gap_seen_ms"] = static_cast<double>(max_raw_gap) * 1e-6;
  item.numbers["samples_lost_by_observer"] = unseen;
  item.numbers["heartbeat_first"] = c.mine.front()->heartbeat;
  item.numbers["heartbeat_last"] = c.mine.back()->heartbeat;
  const std::string summary = fmt::format(
      "{} status samples during the run, longest gap {} (limit {}){}; heartbeat {} .. {} "
      "strictly increasing; {}",
      during, ms(max_gap), ms(kHeartbeatGapLimitNs),
      unseen == 0 ? std::string()
                  : fmt::format(" ({} samples lost by this observer: their heartbeat numbers are "
                                "missing; longest gap between the samples seen {})",
                                unseen, ms(max_raw_gap)),
      c.mine.front()->heartbeat, c.mine.back()->heartbeat, mode_name(expected));
  if (max_gap > kHeartbeatGapLimitNs) return fail(item, summary);
  return pass(item, summary);
}

// 3. QoS / matching ---------------------------------------------------------------------------
std::string judge_offer(const WriterOffer& w, const std::string& type, bool data) {
  std::vector<std::string> wrong;
  if (w.type != type) wrong.push_back("type " + w.type + " (contract: " + type + ")");
  if (!w.reliable) wrong.push_back("BEST_EFFORT (contract: RELIABLE)");
  if (data && w.durability != "VOLATILE") {
    wrong.push_back(w.durability + " durability (contract: VOLATILE)");
  }
  if (w.lease_ns < 0 || w.lease_ns > kContractLeaseNs) {
    wrong.push_back("liveliness lease " + lease_text(w.lease_ns) + " (contract: at most " +
                    ms(kContractLeaseNs) + "; the project's readers ask for 200 ms)");
  }
  if (!w.representations.empty() && std::find(w.representations.begin(), w.representations.end(),
                                              "XCDR1") == w.representations.end()) {
    wrong.push_back("data representation " + join(w.representations, "/") +
                    " (contract: XCDR1, plain CDR)");
  }
  return join(wrong, ", ");
}

std::string offer_text(const WriterOffer& w) {
  return fmt::format("{} {} {} lease {}{}", w.reliable ? "RELIABLE" : "BEST_EFFORT", w.durability,
                     w.liveliness, lease_text(w.lease_ns),
                     w.representations.empty() ? "" : " " + join(w.representations, "/"));
}

std::string prefix_of(const std::string& guid) {
  return guid.substr(0, guid.find('|'));
}

Item qos(const Context& c) {
  Item item = make(3, "qos");
  std::vector<std::string> problems, offers;
  std::set<std::string> prefixes;
  nlohmann::json writers = nlohmann::json::array();
  for (const auto& topic : c.seen.topics) {
    std::vector<const WriterOffer*> found;
    for (const auto& w : c.seen.writers) {
      if (w.topic == topic.name) found.push_back(&w);
    }
    if (found.empty()) {
      problems.push_back("no writer of " + topic.name + " was discovered");
      continue;
    }
    if (found.size() > 1) {
      std::vector<std::string> guids;
      for (const auto* w : found) guids.push_back(w->guid + " ('" + w->participant + "')");
      problems.push_back(fmt::format("{} writers of {}: {} (one writer per data topic)",
                                     found.size(), topic.name, join(guids)));
    }
    for (const auto* w : found) {
      prefixes.insert(prefix_of(w->guid));
      writers.push_back(
          {{"topic", w->topic},
           {"guid", w->guid},
           {"participant", w->participant},
           {"type", w->type},
           {"reliable", w->reliable},
           {"durability", w->durability},
           {"liveliness", w->liveliness},
           {"lease_ms", w->lease_ns < 0
                            ? nlohmann::json(nullptr)
                            : nlohmann::json(static_cast<double>(w->lease_ns) * 1e-6)}});
      if (const std::string wrong = judge_offer(*w, topic.type, true); !wrong.empty()) {
        problems.push_back(topic.name + " writer " + w->guid + " offers " + wrong);
      } else {
        offers.push_back(topic.name + " " + offer_text(*w));
      }
    }
  }
  // Its status writer: the one of the same participant as its data writers (else by name).
  const WriterOffer* status = nullptr;
  for (const auto& w : c.seen.writers) {
    if (w.topic != hil::common::topics::kStatus) continue;
    if (prefixes.count(prefix_of(w.guid)) != 0 || (prefixes.empty() && w.participant == c.role)) {
      status = &w;
    }
  }
  if (status != nullptr) {
    writers.push_back(
        {{"topic", status->topic},
         {"guid", status->guid},
         {"participant", status->participant},
         {"reliable", status->reliable},
         {"lease_ms", status->lease_ns < 0
                          ? nlohmann::json(nullptr)
                          : nlohmann::json(static_cast<double>(status->lease_ns) * 1e-6)}});
    if (const std::string wrong = judge_offer(*status, "hil::ParticipantStatus", false);
        !wrong.empty()) {
      problems.push_back(std::string(hil::common::topics::kStatus) + " writer offers " + wrong);
    } else {
      offers.push_back(std::string(hil::common::topics::kStatus) + " " + offer_text(*status));
    }
  }
  item.numbers["writers"] = writers;
  // In the barrier: its step 0 went out (this observer has it) and yet the run never completed
  // step 0. A volatile sample written before a consumer's reliable reader is matched never reaches
  // it: the participant went READY too early, typically counting a best-effort observer (this one,
  // matched first, or hil-monitor) as a consumer. The project's nodes count reliable readers only.
  bool step0_seen = false;
  for (const auto& d : c.seen.data) {
    step0_seen =
        step0_seen || (d.topic == 0 && !d.safe_state && d.step == 0 && d.run_id == c.run_id);
  }
  if (c.started && !c.setup.free_running && !c.completed && step0_seen &&
      c.failure.find("step 0 not completed") != std::string::npos) {
    problems.push_back(
        "its step 0 went out (this observer received it) but the run never completed step 0 (" +
        c.failure.substr(0, c.failure.find(';')) +
        "): it was most likely READY before its consumers' reliable readers were matched (counting "
        "a best-effort reader, such as this observer's, as a consumer); a participant must wait "
        "for reliable readers only");
  }
  if (!problems.empty()) {
    return fail(item, join(problems, "; ") +
                          (c.started ? "" : "; the run did not start (" + c.failure + ")"));
  }
  if (!c.started) {
    return fail(
        item, "the run did not start (" + c.failure + "); its writers offer " + join(offers, "; "));
  }
  return pass(item,
              "the run started, so every endpoint matched reliably (each participant is READY only "
              "once its reliable peers are matched, and an offer below the contract does not match "
              "the project's readers: the run would not have started); its writers offer " +
                  join(offers, "; "));
}

// 4. stamps ------------------------------------------------------------------------------------
// Every sample of topic `t` (safe-state ones too) of run run_id, with t_ns = step x dt.
void check_run_and_time(const Context& c, std::uint8_t t, std::vector<std::string>& problems) {
  const TopicObservation& topic = c.seen.topics[t];
  std::uint64_t wrong_run = 0, wrong_t = 0;
  std::string first_wrong_run, first_wrong_t;
  for (const auto* d : c.samples(t, true)) {
    if (d->run_id != c.run_id && wrong_run++ == 0) {
      first_wrong_run = fmt::format("step {} has run_id {}", d->step, d->run_id);
    }
    if (d->t_ns != static_cast<std::int64_t>(d->step) * c.dt_ns && wrong_t++ == 0) {
      first_wrong_t = fmt::format("step {} has t_ns {}, step x dt_ns = {}", d->step, d->t_ns,
                                  static_cast<std::int64_t>(d->step) * c.dt_ns);
    }
  }
  if (wrong_run > 0) {
    problems.push_back(fmt::format("{}: {} sample(s) not of run {} ({})", topic.name, wrong_run,
                                   c.run_id, first_wrong_run));
  }
  if (wrong_t > 0) {
    problems.push_back(fmt::format("{}: {} sample(s) with t_ns != step x dt ({})", topic.name,
                                   wrong_t, first_wrong_t));
  }
}

// A lockstep topic's steps not seen: before the first one seen (this observer matched late),
// counted lost by it, or never published (a problem where no consumer would have noticed).
std::string missing_steps_note(const Context& c, const TopicObservation& topic,
                               const std::set<std::uint64_t>& distinct, std::uint64_t missing,
                               std::vector<std::string>& problems) {
  // Steps before the first one seen may have gone out before this observer's reader was
  // matched with the writer (discovery takes some ms; a lockstep run starts at once).
  const std::uint64_t head = distinct.empty() ? c.steps : *distinct.begin();
  const std::uint64_t after = missing > head ? missing - head : 0;
  const bool has_consumer = topic.name != hil::common::topics::kReference;
  if (c.completed && has_consumer) {
    return fmt::format(
        " ({} not seen by this best-effort observer ({} before its first, {} counted lost); "
        "the run's reliable consumers took every step: the run completed)",
        missing, head, topic.lost);
  }
  if (c.completed && after <= topic.lost) {
    return fmt::format(" ({} before the first one seen, {} counted lost by this observer)", head,
                       after);
  }
  if (c.completed) {
    problems.push_back(
        fmt::format("{}: {} step(s) after step {} never published (this observer counted {} "
                    "lost; the topic has no consumer in the run)",
                    topic.name, after, head, topic.lost));
    return "";
  }
  return " (completeness not judged: the run did not complete)";
}

// The steps of topic `t` (safe-state samples excluded): strictly increasing when free-running;
// in the barrier each step once, in order, within the run, and which were not seen.
void check_steps(const Context& c, std::uint8_t t, nlohmann::json& per_topic,
                 std::vector<std::string>& problems, std::vector<std::string>& notes) {
  const TopicObservation& topic = c.seen.topics[t];
  const auto steps = c.samples(t);
  std::set<std::uint64_t> distinct;
  std::uint64_t duplicates = 0, out_of_order = 0, beyond = 0;
  std::string first_order;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::uint64_t s = steps[i]->step;
    if (!distinct.insert(s).second) ++duplicates;
    if (i > 0 && s <= steps[i - 1]->step && out_of_order++ == 0) {
      first_order = fmt::format("step {} after step {}", s, steps[i - 1]->step);
    }
    if (!c.setup.free_running && s >= c.steps) ++beyond;
  }
  per_topic[topic.name] = {{"samples", steps.size()},
                           {"distinct_steps", distinct.size()},
                           {"lost_by_observer", topic.lost}};
  if (c.setup.free_running) {
    if (out_of_order > 0) {
      problems.push_back(fmt::format("{}: steps not strictly increasing: {} time(s), first {}",
                                     topic.name, out_of_order, first_order));
    }
    notes.push_back(fmt::format(
        "{}: {} samples, steps strictly increasing{}", topic.name, steps.size(),
        steps.empty() ? "" : fmt::format(" ({} .. {})", steps.front()->step, steps.back()->step)));
    return;
  }
  if (duplicates > 0) {
    problems.push_back(
        fmt::format("{}: {} step(s) published more than once", topic.name, duplicates));
  }
  if (out_of_order > duplicates) {
    problems.push_back(fmt::format("{}: steps out of order ({})", topic.name, first_order));
  }
  if (beyond > 0) {
    problems.push_back(fmt::format("{}: {} sample(s) with a step >= the run's {} steps", topic.name,
                                   beyond, c.steps));
  }
  const std::uint64_t missing = c.steps > distinct.size() ? c.steps - distinct.size() : 0;
  per_topic[topic.name]["missing"] = missing;
  std::string note = fmt::format("{}: {} of {} steps seen, each once, in order", topic.name,
                                 distinct.size(), c.steps);
  if (missing > 0) note += missing_steps_note(c, topic, distinct, missing, problems);
  notes.push_back(note);
}

// The consumers: what they rejected of its topics (their logs), and their counters; the text
// "consumers' rejected_samples: ...".
std::string check_consumers(const Context& c, Item& item, std::vector<std::string>& problems) {
  std::vector<std::string> counters;
  for (const auto& consumer : consumers_of(c.setup.role)) {
    nlohmann::json count = nullptr;
    if (c.run.metrics_found && c.run.metrics.contains("processes") &&
        c.run.metrics["processes"].contains(consumer)) {
      count =
          c.run.metrics["processes"][consumer].value("rejected_samples", nlohmann::json(nullptr));
    }
    counters.push_back(
        consumer + " " +
        (count.is_number() ? std::to_string(count.get<std::uint64_t>()) : std::string("n/a")));
    const auto lines = c.run.rejected_lines.find(consumer);
    if (lines != c.run.rejected_lines.end() && lines->second > 0) {
      problems.push_back(fmt::format("{} rejected {} of its sample(s): {}", consumer, lines->second,
                                     c.run.first_rejected_line.at(consumer)));
    }
    item.numbers["rejected_samples"][consumer] = count;
  }
  std::string consumers = "consumers' rejected_samples: " + join(counters);
  if (!c.mine.empty()) {  // not judged here: what it rejected of its own input
    consumers += fmt::format(" (it rejected {} itself)", c.mine.back()->rejected);
    item.numbers["rejected_by_itself"] = c.mine.back()->rejected;
  }
  return consumers;
}

Item stamps(const Context& c) {
  Item item = make(4, "stamps");
  if (c.run_id == 0) return skip(item, "no run configuration seen");
  if (c.samples(0, true).empty()) {
    return skip(item, std::string("no sample of ") + c.seen.topics[0].name + " was seen" +
                          (c.started ? "" : ": the run did not start"));
  }
  std::vector<std::string> problems, notes;
  nlohmann::json per_topic = nlohmann::json::object();
  for (std::uint8_t t = 0; t < c.seen.topics.size(); ++t) {
    check_run_and_time(c, t, problems);
    check_steps(c, t, per_topic, problems, notes);
  }
  if (c.setup.role == Role::kActuator) {  // its last sample (not judged: not a step's sample)
    std::vector<std::string> safe;
    for (const auto& s : c.seen.safe_samples) {
      if (s.run_id == c.run_id) safe.push_back("step " + std::to_string(s.step));
    }
    notes.push_back(safe.empty() ? std::string("no safe-state sample (status 16) seen")
                                 : "its safe-state sample (status 16) as " + join(safe));
  }
  const std::string consumers = check_consumers(c, item, problems);
  item.numbers["topics"] = per_topic;
  if (!problems.empty()) return fail(item, join(problems, "; ") + "; " + consumers);
  return pass(item, fmt::format("run_id {} and t_ns = step x {} ns on every sample; {}; {}",
                                c.run_id, c.dt_ns, join(notes, "; "), consumers));
}

// 5. ranges ------------------------------------------------------------------------------------
Item ranges(const Context& c) {
  Item item = make(5, "ranges");
  std::vector<std::string> problems;
  std::uint64_t checked = 0;
  for (const auto& topic : c.seen.topics) {
    checked += topic.samples;
    if (topic.range_violations > 0) {
      problems.push_back(fmt::format("{}: {} sample(s) out of range, first {}", topic.name,
                                     topic.range_violations, topic.first_violation));
    }
  }
  if (c.run.row_violations > 0) {
    problems.push_back(fmt::format("timeseries.csv: {} row(s) out of range, first {}",
                                   c.run.row_violations, c.run.first_row_violation));
  }
  std::vector<std::string> maxima;
  for (const auto& [column, value] : c.run.max_abs_deg) {
    maxima.push_back(
        fmt::format("|{}| <= {:.3g} {}", column, value, column == "q_radps" ? "deg/s" : "deg"));
    item.numbers["max_abs_deg"][column] = value;
  }
  item.numbers["samples_checked"] = checked;
  item.numbers["rows_checked"] = c.run.rows;
  if (!problems.empty()) return fail(item, join(problems, "; "));
  if (checked == 0 && c.run.rows == 0) return skip(item, "no sample of its topics was seen");
  return pass(item, fmt::format("{} samples seen and {} recorded rows: every value finite, angles "
                                "within +-90 deg{}{}",
                                checked, c.run.rows, maxima.empty() ? "" : " (",
                                join(maxima) + (maxima.empty() ? "" : ")")));
}

// 6. rate (free-running) -----------------------------------------------------------------------
Item rate(const Context& c) {
  Item item = make(6, "rate");
  if (!c.setup.free_running) {
    return skip(item,
                "in the barrier: it steps on the clock's ticks, it has no periods of its own");
  }
  if (!c.started) return skip(item, "the run did not start");
  const auto steps = c.samples(0);
  std::set<std::uint64_t> distinct;
  std::uint64_t last = 0, first = 0;
  std::int64_t longest = 0;  // in periods: the longest run of periods without a sample
  for (std::size_t i = 0; i < steps.size(); ++i) {
    distinct.insert(steps[i]->step);
    if (i == 0) first = steps[i]->step;
    if (i > 0 && steps[i]->step > steps[i - 1]->step) {
      longest =
          std::max(longest, static_cast<std::int64_t>(steps[i]->step - steps[i - 1]->step) - 1);
    }
    last = std::max(last, steps[i]->step);
  }
  std::uint64_t status_last = 0, overruns = 0;
  for (const auto* st : c.mine) {
    if (st->run_id != c.run_id) continue;
    status_last = std::max(status_last, st->last_step);
    overruns = std::max(overruns, st->overruns);
  }
  // Its periods from the first sample this observer saw: the observer can match the rig's writer
  // some tens of ms after the rig started publishing (discovery), so earlier steps say nothing.
  const std::uint64_t periods =
      steps.empty() ? status_last + 1 : std::max(last, status_last) - first + 1;
  // The tail: from its last sample to the end of the run (the clock's step at TICK_STOP, or its
  // own period count).
  const std::uint64_t end_period = std::max(c.stop_seen ? c.stop_step : 0, status_last);
  if (end_period > last) longest = std::max(longest, static_cast<std::int64_t>(end_period - last));
  if (steps.empty()) longest = static_cast<std::int64_t>(end_period);
  const std::uint64_t lost = c.seen.topics.empty() ? 0 : c.seen.topics[0].lost;
  const std::uint64_t gaps = periods > distinct.size() ? periods - distinct.size() : 0;
  const std::uint64_t own_gaps = gaps > lost ? gaps - lost : 0;
  // A deadline it skipped is a gap in its steps and one of its overruns: the larger of the two.
  const std::uint64_t missed = std::max(own_gaps, overruns);
  const double fraction =
      periods > 0 ? static_cast<double>(missed) / static_cast<double>(periods) : 1.0;
  // A gap this observer knows it lost samples in may be its own: the lost count is taken off.
  const std::int64_t silent = std::max<std::int64_t>(0, longest - static_cast<std::int64_t>(lost));
  const double silence_s = static_cast<double>(silent) * static_cast<double>(c.dt_ns) * 1e-9;
  item.numbers = {
      {"periods", periods},
      {"first_step_seen", steps.empty() ? nlohmann::json(nullptr) : nlohmann::json(first)},
      {"samples_seen", distinct.size()},
      {"periods_without_sample", gaps},
      {"lost_by_observer", lost},
      {"overruns_reported", overruns},
      {"missed", missed},
      {"missed_fraction", fraction},
      {"longest_silence_s", silence_s}};
  const std::string numbers = fmt::format(
      "missed {} of its {} periods from step {} on ({:.2f}%): {} periods without a sample ({} of "
      "them counted lost by this observer), {} missed deadlines in its own status; longest silence "
      "in its steps {:.3f} s, less what this observer lost (watchdog.rig_silence_s {:.3g} s)",
      missed, periods, steps.empty() ? 0 : first, 100.0 * fraction, gaps, lost, overruns, silence_s,
      c.setup.rig_silence_s);
  const std::string silence_message = fmt::format(
      "no new {} sample from the {}", c.seen.topics.empty() ? "" : c.seen.topics[0].name, c.role);
  if (!c.completed && c.failure.find(silence_message) != std::string::npos) {
    const std::size_t at = c.failure.find(silence_message);
    const std::size_t from = c.failure.rfind("; ", at);
    const std::size_t to = c.failure.find("; ", at);
    const std::string clause =
        c.failure.substr(from == std::string::npos ? 0 : from + 2,
                         to == std::string::npos ? std::string::npos
                                                 : to - (from == std::string::npos ? 0 : from + 2));
    return fail(item, "its consumers' watchdog failed the run (" + clause + "); " + numbers);
  }
  if (silence_s >= c.setup.rig_silence_s) {
    return fail(item, "it fell silent longer than the consumers allow: " + numbers);
  }
  if (fraction > 0.5) return fail(item, "it missed more than half of its periods: " + numbers);
  return pass(item, numbers);
}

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

}  // namespace

std::vector<Item> judge(const CheckSetup& setup, const Observation& seen,
                        const ProcessFacts& process, const FreezeFacts& freeze,
                        const RunFacts& run) {
  const Context c(setup, seen, process, freeze, run);
  return {discovery(c), heartbeat(c), qos(c),         stamps(c),     ranges(c),
          rate(c),      stop(c),      stale_input(c), safe_state(c), run_item(c)};
}

}  // namespace hil::rig_check
