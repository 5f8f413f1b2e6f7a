// hil-rig-check's items 4 to 6 (docs/rig-check.md): the participant's data samples, their stamps
// (run, time, steps) and what its consumers rejected, their ranges, and its rate when free-running.
#include <algorithm>
#include <set>

#include <spdlog/fmt/fmt.h>

#include "hil/framework/node.hpp"
#include "judge_parts.hpp"

namespace hil::rig_check::judging {

// 4. stamps ------------------------------------------------------------------------------------
namespace {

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

}  // namespace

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

}  // namespace hil::rig_check::judging
