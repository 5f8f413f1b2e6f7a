// hil-rig-check's items 1 to 3 (docs/rig-check.md): the participant on the domain, its
// discovery and lifecycle, its heartbeat, and the QoS its writers offer.
#include <algorithm>
#include <cstdlib>
#include <set>

#include <spdlog/fmt/fmt.h>

#include "hil/framework/node.hpp"
#include "judge_parts.hpp"

namespace hil::rig_check::judging {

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
namespace {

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

// The writer's liveliness lease for the report: in ms, null if infinite.
nlohmann::json lease_ms(const WriterOffer& w) {
  return w.lease_ns < 0 ? nlohmann::json(nullptr)
                        : nlohmann::json(static_cast<double>(w.lease_ns) * 1e-6);
}

std::string prefix_of(const std::string& guid) {
  return guid.substr(0, guid.find('|'));
}

}  // namespace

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
      writers.push_back({{"topic", w->topic},
                         {"guid", w->guid},
                         {"participant", w->participant},
                         {"type", w->type},
                         {"reliable", w->reliable},
                         {"durability", w->durability},
                         {"liveliness", w->liveliness},
                         {"lease_ms", lease_ms(*w)}});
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
    writers.push_back({{"topic", status->topic},
                       {"guid", status->guid},
                       {"participant", status->participant},
                       {"reliable", status->reliable},
                       {"lease_ms", lease_ms(*status)}});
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

}  // namespace hil::rig_check::judging
