// hil-monitor: see the testbench's topics live (docs/monitor.md). A read-only participant: it
// never writes, and it is not in the barrier, so it never slows a run (a slow monitor loses its
// own samples, not the loop's).
//   hil-monitor list [--wait-s S] [--expect NAME,...] [--expect-topic TOPIC:W:R]
//       participants (from their status) and topics (discovery)
//   hil-monitor echo TOPIC [--count N]                 samples as text with units
//   hil-monitor hz TOPIC [--count N] [--duration-s S]  rate and inter-arrival jitter, per second
//   hil-monitor watch [--count N] [--duration-s S]     the loop at a glance
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/common/dds/participant.hpp"
#include "hil/common/dds/transport.hpp"
#include "hil/framework/node.hpp"
#include "hil/monitor/commands.hpp"
#include "hil/monitor/format.hpp"
#include "hil/monitor/loop_tap.hpp"
#include "hil/monitor/observer.hpp"

#include <spdlog/fmt/fmt.h>

namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;
namespace fdds = eprosima::fastdds::dds;

// What hz needs of a sample besides its text: when it arrived here (CLOCK_MONOTONIC), the
// writer's source timestamp (CLOCK_REALTIME of the writer at write(), set by Fast DDS), and the
// step of a per-step sample (its StepStamp).
struct SampleMeta {
  std::int64_t arrival_ns = 0;
  std::int64_t source_ns = 0;
  bool has_step = false;
  std::uint64_t step = 0;
};
// One sample as text, with its arrival and stamps.
using OnSample = std::function<void(const std::string& text, const SampleMeta& meta)>;
using Subscribe = std::function<std::shared_ptr<void>(hdds::Participant&, const OnSample&)>;

template <class T, class = void>
struct HasStepStamp : std::false_type {};
template <class T>
struct HasStepStamp<T, std::void_t<decltype(std::declval<const T&>().stamp().step())>>
    : std::true_type {};

template <class T, class PubSubType>
Subscribe subscriber(const char* topic, hdds::QosPreset qos) {
  return [topic, qos](hdds::Participant& participant, const OnSample& on_sample) {
    return std::make_shared<hdds::Reader<T, PubSubType>>(participant.make_reader<T, PubSubType>(
        topic, qos, [on_sample](const T& sample, const hdds::SampleInfo& info) {
          SampleMeta meta;
          meta.arrival_ns = monotonic_ns();
          meta.source_ns = info.source_timestamp.to_ns();
          if constexpr (HasStepStamp<T>::value) {
            meta.has_step = true;
            meta.step = sample.stamp().step();
          }
          on_sample(hil::monitor::format(sample), meta);
        }));
  };
}

// A per-step topic's subscriber, with the observer's QoS (hil::monitor::observer_qos).
template <class T, class PubSubType>
Subscribe per_step(const char* topic, std::int32_t depth = kRealtimeDataDepth) {
  return subscriber<T, PubSubType>(topic, hil::monitor::observer_qos(hdds::per_step_qos(depth)));
}

struct TopicEntry {
  const char* type;
  Subscribe subscribe;
};

// The contract's topics (docs/topics.md). Readers ask for what the writers offer.
const std::map<std::string, TopicEntry>& known_topics() {
  static const std::map<std::string, TopicEntry> table = {
      {topics::kPlantState,
       {"hil::PlantState",
        per_step<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState)}},
      {topics::kActuatorCommand,
       {"hil::ActuatorCommand",
        per_step<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(topics::kActuatorCommand)}},
      {topics::kActuatorOutput,
       {"hil::ActuatorOutput",
        per_step<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(topics::kActuatorOutput)}},
      {topics::kReference,
       {"hil::Reference", per_step<hil::Reference, hil::ReferencePubSubType>(topics::kReference)}},
      {topics::kDiagnostics,
       {"hil::ControllerDiagnostics",
        per_step<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
            topics::kDiagnostics)}},
      {topics::kTick,
       {"hil::ClockTick", per_step<hil::ClockTick, hil::ClockTickPubSubType>(topics::kTick)}},
      {topics::kControl,
       {"hil::ClockTick",
        per_step<hil::ClockTick, hil::ClockTickPubSubType>(topics::kControl, 64)}},
      {topics::kAck,
       {"hil::StepAck", per_step<hil::StepAck, hil::StepAckPubSubType>(topics::kAck)}},
      {topics::kStatus,
       {"hil::ParticipantStatus",
        subscriber<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
            topics::kStatus, hil::monitor::observer_qos(hdds::status_qos(64)))}},
      {topics::kRunConfig,
       {"hil::RunConfig", subscriber<hil::RunConfig, hil::RunConfigPubSubType>(
                              topics::kRunConfig, hdds::durable_qos())}},
  };
  return table;
}

std::string known_list() {
  std::string out;
  for (const auto& [name, entry] : known_topics()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

const TopicEntry* find_topic(const std::string& topic) {
  const auto it = known_topics().find(topic);
  if (it == known_topics().end()) {
    std::fprintf(stderr, "hil-monitor: unknown topic '%s' (known: %s)\n", topic.c_str(),
                 known_list().c_str());
    return nullptr;
  }
  return &it->second;
}

bool sleep_interruptible(std::chrono::milliseconds total) {
  const auto end = std::chrono::steady_clock::now() + total;
  while (std::chrono::steady_clock::now() < end) {
    if (Shutdown::requested()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int run_echo(const NodeOptions& options, const std::string& topic, std::uint64_t count,
             double timeout_s) {
  const TopicEntry* entry = find_topic(topic);
  if (entry == nullptr) return kExitUsage;
  auto participant = hil::monitor::make_observer_participant(options);
  std::mutex mutex;
  std::uint64_t printed = 0;
  auto reader = entry->subscribe(*participant, [&](const std::string& text, const SampleMeta&) {
    std::lock_guard<std::mutex> lock(mutex);
    if (count != 0 && printed >= count) return;
    std::printf("%s: %s\n", topic.c_str(), text.c_str());
    std::fflush(stdout);
    ++printed;
  });
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  while (!Shutdown::requested()) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (count != 0 && printed >= count) break;
    }
    if (timeout_s > 0 && std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  reader.reset();
  participant.reset();
  if (printed == 0) {
    std::fprintf(stderr, "hil-monitor: no sample on %s within %g s (domain %d)\n", topic.c_str(),
                 timeout_s, options.common.domain_id);
    return kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

// Rate and inter-arrival jitter per window; with --count, stops after N samples. At the end, a
// summary over every sample counted (from the first to the last arrival), with what the samples
// themselves say about the same stretch: their writer's source timestamps and their steps, so a
// caller can check the measured rate against the writer's own (tests/monitor/monitor_cli.sh).
int run_hz(const NodeOptions& options, const std::string& topic, double duration_s, double window_s,
           std::uint64_t count) {
  const TopicEntry* entry = find_topic(topic);
  if (entry == nullptr) return kExitUsage;
  auto participant = hil::monitor::make_observer_participant(options);
  std::mutex mutex;
  std::vector<std::int64_t> arrivals;  // of the current window
  std::uint64_t total = 0;
  SampleMeta first, last;
  auto reader = entry->subscribe(*participant, [&](const std::string&, const SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex);
    if (count != 0 && total >= count) return;  // the N samples are counted: the rest is not
    arrivals.push_back(meta.arrival_ns);
    if (total == 0) first = meta;
    last = meta;
    ++total;
  });
  using SteadyClock = std::chrono::steady_clock;
  const auto start = SteadyClock::now();
  auto window_start = start;
  const auto window = std::chrono::duration<double>(window_s);
  while (!Shutdown::requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto now = SteadyClock::now();
    bool counted = false;
    std::vector<std::int64_t> samples;
    const bool window_done = now - window_start >= window;
    {
      std::lock_guard<std::mutex> lock(mutex);
      counted = count != 0 && total >= count;
      if (window_done) samples.swap(arrivals);
    }
    // With --count, the last (partial) window is not printed: its samples are in the total.
    if (counted) break;
    if (!window_done) continue;
    // The rate over the window's real length (a loaded machine wakes this thread late).
    const double length_s = std::chrono::duration<double>(now - window_start).count();
    window_start = now;
    if (samples.size() < 2) {
      std::printf("%s: %zu sample(s) in %.1f s\n", topic.c_str(), samples.size(), length_s);
    } else {
      double sum = 0, sum2 = 0, lo = 1e300, hi = 0;
      for (std::size_t i = 1; i < samples.size(); ++i) {
        const double gap = static_cast<double>(samples[i] - samples[i - 1]) * 1e-6;  // ms
        sum += gap;
        sum2 += gap * gap;
        lo = std::min(lo, gap);
        hi = std::max(hi, gap);
      }
      const double n = static_cast<double>(samples.size() - 1);
      const double mean = sum / n;
      const double sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
      std::printf(
          "%s: %.1f Hz  inter-arrival mean %.3f ms  std %.3f ms  min %.3f ms  max %.3f ms  (%zu "
          "samples)\n",
          topic.c_str(), static_cast<double>(samples.size()) / length_s, mean, sd, lo, hi,
          samples.size());
    }
    std::fflush(stdout);
    if (duration_s > 0 && now - start >= std::chrono::duration<double>(duration_s)) break;
  }
  reader.reset();
  participant.reset();
  // The callback cannot run any more: the reader and its participant are gone.
  if (total == 0) {
    std::fprintf(stderr, "hil-monitor: no sample on %s (domain %d)\n", topic.c_str(),
                 options.common.domain_id);
    return kExitFailure;
  }
  if (total >= 2) {
    const double arrival_s = static_cast<double>(last.arrival_ns - first.arrival_ns) * 1e-9;
    const double source_s = static_cast<double>(last.source_ns - first.source_ns) * 1e-9;
    std::string steps;
    if (first.has_step) steps = fmt::format("; steps {} to {}", first.step, last.step);
    std::printf(
        "%s: total %llu samples in %.6f s (first to last arrival): %.1f Hz; their source "
        "timestamps %.6f s apart%s\n",
        topic.c_str(), static_cast<unsigned long long>(total), arrival_s,
        arrival_s > 0 ? static_cast<double>(total - 1) / arrival_s : 0.0, source_s, steps.c_str());
  } else {
    std::printf("%s: total 1 sample\n", topic.c_str());
  }
  std::fflush(stdout);
  if (count != 0 && total < count) {
    std::fprintf(stderr, "hil-monitor: %llu of %llu samples on %s (domain %d)\n",
                 static_cast<unsigned long long>(total), static_cast<unsigned long long>(count),
                 topic.c_str(), options.common.domain_id);
    return Shutdown::requested() ? kExitInterrupted : kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

// Topics and their endpoints, from Fast DDS's discovery.
class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  struct Counts {
    std::string type;
    std::set<std::string> writers, readers;
  };
  // One discovered endpoint: its topic, type, whether it writes, its participant's GUID prefix.
  struct Endpoint {
    std::string topic, type, prefix;
    bool writer = false;
  };
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    update(info.info.topicName().to_string(), info.info.typeName().to_string(),
           guid(info.info.guid()), true,
           info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    update(info.info.topicName().to_string(), info.info.typeName().to_string(),
           guid(info.info.guid()), false,
           info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER);
  }
  std::map<std::string, Counts> topics() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return topics_;
  }
  std::map<std::string, Endpoint> endpoints() const {  // by GUID
    std::lock_guard<std::mutex> lock(mutex_);
    return endpoints_;
  }

 private:
  static std::string guid(const eprosima::fastrtps::rtps::GUID_t& g) {
    std::ostringstream out;
    out << g;
    return out.str();
  }
  void update(const std::string& topic, const std::string& type, const std::string& id, bool writer,
              bool discovered) {
    std::lock_guard<std::mutex> lock(mutex_);
    Counts& c = topics_[topic];
    c.type = type;
    auto& set = writer ? c.writers : c.readers;
    if (discovered) {
      set.insert(id);
      // "01.0f....|0.0.1.3": the participant's prefix is the part before '|'.
      if (endpoints_.size() < 4096)
        endpoints_[id] = {topic, type, id.substr(0, id.find('|')), writer};
    } else {
      set.erase(id);
      endpoints_.erase(id);
    }
  }
  mutable std::mutex mutex_;
  std::map<std::string, Counts> topics_;
  std::map<std::string, Endpoint> endpoints_;
};

// Endpoints on contract topics that do not belong to the run's processes as the contract has them
// (docs/topics.md, "Who may write what"): another type under a contract topic name, a participant
// that publishes no ParticipantStatus, a writer whose participant is not the topic's role. They are
// never used by the run; listing them says who else is on the domain.
std::vector<std::string> foreign_endpoints(
    const std::map<std::string, DiscoveryListener::Endpoint>& endpoints,
    const std::map<std::string, std::string>& name_of_prefix) {
  std::vector<std::string> lines;
  for (const auto& [id, e] : endpoints) {
    const auto known = known_topics().find(e.topic);
    if (known == known_topics().end()) continue;  // not a contract topic
    const auto named = name_of_prefix.find(e.prefix);
    const std::string who = named == name_of_prefix.end() ? "" : named->second;
    std::string why;
    if (e.type != known->second.type) {
      why = "type " + e.type + ", not " + known->second.type;
    } else if (who.empty()) {
      why = "its participant publishes no " + std::string(topics::kStatus);
    } else if (const char* role = topics::writer_role(e.topic.c_str());
               e.writer && role != nullptr && who != role) {
      why = "written by '" + who + "', not the " + role;
    }
    if (why.empty()) continue;
    lines.push_back(fmt::format("  {:<28} {:<6} {}  FOREIGN: {}", e.topic,
                                e.writer ? "writer" : "reader", id, why));
  }
  return lines;
}

// The loop at a glance: the latest sample of each per-step topic, the rate, every participant's
// state. Reads only the latest (best effort, no queue to drain), so it keeps up at any speed.
// A "full" refresh (what --count counts) shows the whole loop: a step newer than the previous
// full refresh's, from all three per-step topics, at least one whole step in the metrics window,
// and a status from the clock and from every participant the run configuration names in its
// barrier.
int run_watch(const NodeOptions& options, double duration_s, double period_s, bool plain,
              double window_s, std::uint64_t count) {
  auto participant = hil::monitor::make_observer_participant(options);
  hil::monitor::LoopMetricsOptions metrics_options;
  metrics_options.window_s = window_s;
  std::mutex metrics_mutex;
  hil::monitor::LoopMetrics metrics(metrics_options);
  std::uint64_t newest = 0;
  // The metrics need every step of the window; the join gives whole steps (those whose three
  // samples all reached the monitor) and counts the others.
  hil::monitor::LoopTap tap(*participant, [&](const hil::monitor::LoopSample& sample) {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    if (sample.step < newest) metrics.reset();  // a new run on the domain
    newest = sample.step;
    metrics.add(sample);
  });
  constexpr double kDeg = 57.29577951308232;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t last_step = 0;
  bool have_last = false;
  auto last_time = start;
  bool seen = false;
  std::uint64_t full_refreshes = 0, last_full_step = 0;
  while (!Shutdown::requested()) {
    if (!sleep_interruptible(std::chrono::milliseconds(static_cast<long>(period_s * 1000)))) break;
    unsigned parts = 0;
    const hil::monitor::LoopSample x = tap.latest(&parts);
    const auto peers = tap.participants();
    const auto config = tap.run_config();
    hil::monitor::LoopMetricsSnapshot snapshot;
    {
      std::lock_guard<std::mutex> lock(metrics_mutex);
      snapshot = metrics.snapshot();
    }
    const bool have_diag = (parts & 2u) != 0;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - last_time).count();
    // The rate needs a step seen at the previous refresh.
    const double rate = have_last && elapsed > 0 && x.step >= last_step
                            ? static_cast<double>(x.step - last_step) / elapsed
                            : 0.0;
    last_step = x.step;
    have_last = have_diag;
    last_time = now;
    seen = seen || parts != 0 || !peers.empty();
    const std::int64_t dt_ns = config ? config->dt_ns() : 0;
    std::string text = fmt::format(
        "step {}  t {:.3f} s  gamma_d {:+.3f} deg  gamma {:+.3f} deg  e {:+.3f} deg  u {:+.3f} "
        "deg  delta {:+.3f} deg  zeta {:+.3f}  N(zeta) {:+.3f}  |  {:.0f} steps/s  rtf {:.2f}",
        x.step, x.t_s, x.gamma_d_rad * kDeg, x.gamma_rad * kDeg,
        (x.gamma_rad - x.gamma_d_rad) * kDeg, x.u_rad * kDeg, x.delta_rad * kDeg, x.zeta,
        x.nussbaum, rate, dt_ns > 0 ? rate * static_cast<double>(dt_ns) * 1e-9 : 0.0);
    std::string states;
    for (const auto& [name, peer] : peers) {
      states += fmt::format("{}{} {}", states.empty() ? "" : ", ", name,
                            lifecycle_state_name(peer.state()));
      if (name == names::kClock) text += fmt::format("  overruns {}", peer.overruns());
    }
    text += "  |  " + (states.empty() ? std::string("no participant seen") : states);
    const std::string metrics_text = hil::monitor::format(snapshot);
    // The clock too: it is in every run, and its status carries the overruns shown above.
    bool everyone = config.has_value() && peers.count(names::kClock) > 0;
    if (config) {
      for (const auto& name : config->required())
        everyone = everyone && peers.count(name.to_string()) > 0;
    }
    if (parts == 7u && snapshot.steps > 0 && everyone &&
        (full_refreshes == 0 || x.step > last_full_step)) {
      ++full_refreshes;
      last_full_step = x.step;
    }
    if (plain) {
      std::printf("watch: %s\nwatch: %s\n", text.c_str(), metrics_text.c_str());
    } else {
      std::printf("\033[H\033[2J%s\n%s\n", text.c_str(), metrics_text.c_str());  // one screen
    }
    std::fflush(stdout);
    if (count != 0 && full_refreshes >= count) break;
    if (duration_s > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(duration_s)) {
      break;
    }
  }
  if (tap.steps_dropped() > 0) {
    std::fprintf(stderr,
                 "hil-monitor: %llu step(s) not whole at the monitor (left out of the "
                 "metrics), %llu joined\n",
                 static_cast<unsigned long long>(tap.steps_dropped()),
                 static_cast<unsigned long long>(tap.steps_joined()));
  }
  if (!seen) {
    std::fprintf(stderr, "hil-monitor: nothing seen on domain %d\n", options.common.domain_id);
    return kExitFailure;
  }
  if (count != 0 && full_refreshes < count && !Shutdown::requested()) {
    std::fprintf(stderr, "hil-monitor: %llu of %llu full refreshes (domain %d)\n",
                 static_cast<unsigned long long>(full_refreshes),
                 static_cast<unsigned long long>(count), options.common.domain_id);
    return kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

// list --expect-topic TOPIC[:W[:R]]: at least W writers and R readers discovered (default 1 and 1).
struct TopicExpectation {
  std::string topic;
  std::size_t writers = 1, readers = 1;
};

// "TOPIC", "TOPIC:W" or "TOPIC:W:R"; false (and a message) for anything else.
bool parse_topic_expectation(const std::string& text, TopicExpectation* out) {
  const auto number = [](const std::string& part, std::size_t* value) {
    if (part.empty() || part.size() > 6 ||
        part.find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
    *value = static_cast<std::size_t>(std::stoul(part));
    return true;
  };
  const auto first = text.find(':');
  out->topic = text.substr(0, first);
  bool ok = !out->topic.empty();
  if (ok && first != std::string::npos) {
    const auto second = text.find(':', first + 1);
    ok = number(text.substr(first + 1,
                            second == std::string::npos ? std::string::npos : second - first - 1),
                &out->writers);
    if (ok && second != std::string::npos) ok = number(text.substr(second + 1), &out->readers);
  }
  if (!ok) {
    std::fprintf(stderr,
                 "hil-monitor list: --expect-topic %s: expected TOPIC, TOPIC:WRITERS or "
                 "TOPIC:WRITERS:READERS (e.g. hil/plant/state:1:2)\n",
                 text.c_str());
  }
  return ok;
}

// The list on stdout: participants (from their status), topics (from discovery), and the endpoints
// of contract topics that belong to no participant of a run.
void print_list(int domain_id, const std::map<std::string, hil::ParticipantStatus>& seen,
                const std::map<std::string, DiscoveryListener::Counts>& found,
                const std::vector<std::string>& foreign) {
  std::printf("participants (domain %d, from %s):\n", domain_id, topics::kStatus);
  std::printf("  %-12s %-20s %8s %-9s %-13s %10s %9s\n", "name", "host", "pid", "state", "mode",
              "last step", "overruns");
  for (const auto& [key, s] : seen) {
    std::printf("  %-12s %-20s %8d %-9s %-13s %10llu %9llu\n", s.participant().to_string().c_str(),
                s.host().to_string().c_str(), s.pid(), lifecycle_state_name(s.state()),
                hil::monitor::mode_name(s.mode()), static_cast<unsigned long long>(s.last_step()),
                static_cast<unsigned long long>(s.overruns()));
  }
  std::printf("topics (discovered):\n");
  std::printf("  %-28s %-28s %7s %7s\n", "topic", "type", "writers", "readers");
  for (const auto& [topic, c] : found) {
    std::printf("  %-28s %-28s %7zu %7zu\n", topic.c_str(), c.type.c_str(), c.writers.size(),
                c.readers.size());
  }
  if (!foreign.empty()) {
    std::printf("foreign endpoints on contract topics (never used by a run: docs/topics.md):\n");
    for (const auto& line : foreign) std::printf("%s\n", line.c_str());
  }
}

// Listens for wait_s, or, with expectations, until they are all met (at most wait_s); then prints.
// Exit 1 if an expectation was not met (named on stderr) or nothing was seen.
int run_list(const NodeOptions& options, double wait_s, const std::vector<std::string>& expect,
             const std::vector<std::string>& expect_topics) {
  std::vector<TopicExpectation> topic_expectations;
  for (const auto& text : expect_topics) {
    TopicExpectation e;
    if (!parse_topic_expectation(text, &e)) return kExitUsage;
    if (known_topics().count(e.topic) == 0) {
      std::fprintf(stderr, "hil-monitor list: --expect-topic: unknown topic '%s' (known: %s)\n",
                   e.topic.c_str(), known_list().c_str());
      return kExitUsage;
    }
    topic_expectations.push_back(e);
  }
  auto participant = hil::monitor::make_observer_participant(options);
  DiscoveryListener discovery;
  participant->native()->set_listener(&discovery, fdds::StatusMask::none());
  std::mutex mutex;
  std::map<std::string, hil::ParticipantStatus> status;
  std::map<std::string, std::string> name_of_prefix;  // who says it is who, by GUID prefix
  auto status_reader =
      participant->make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
          topics::kStatus, hdds::status_qos(64),
          [&](const hil::ParticipantStatus& s, const hdds::SampleInfo& info) {
            std::lock_guard<std::mutex> lock(mutex);
            status[s.participant().to_string() + "@" + s.host().to_string() + ":" +
                   std::to_string(s.pid())] = s;
            if (name_of_prefix.size() < 1024) {
              name_of_prefix[hil::common::to_string(hdds::writer_prefix(info))] =
                  s.participant().to_string();
            }
          });
  // What is still missing of the expectations ("" once every one is met).
  const auto unmet = [&]() {
    std::string missing;
    const auto add = [&missing](const std::string& what) {
      missing += (missing.empty() ? "" : "; ") + what;
    };
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (const auto& name : expect) {
        bool found = false;
        for (const auto& [key, s] : status) found = found || s.participant().to_string() == name;
        if (!found) add("no status from " + name);
      }
    }
    const auto found = discovery.topics();
    for (const auto& e : topic_expectations) {
      const auto it = found.find(e.topic);
      const std::size_t w = it == found.end() ? 0 : it->second.writers.size();
      const std::size_t r = it == found.end() ? 0 : it->second.readers.size();
      if (w < e.writers || r < e.readers) {
        add(fmt::format("{}: {} writer(s), {} reader(s), expected at least {} and {}", e.topic, w,
                        r, e.writers, e.readers));
      }
    }
    return missing;
  };
  const bool expecting = !expect.empty() || !topic_expectations.empty();
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(wait_s * 1000));
  if (!expecting) {
    sleep_interruptible(std::chrono::milliseconds(static_cast<long>(wait_s * 1000)));
  } else {
    while (!Shutdown::requested() && std::chrono::steady_clock::now() < deadline &&
           !unmet().empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  const std::string missing = expecting ? unmet() : std::string();
  const auto found = discovery.topics();
  const auto endpoints = discovery.endpoints();
  participant->native()->set_listener(nullptr);
  std::map<std::string, hil::ParticipantStatus> seen;
  std::map<std::string, std::string> names;
  {
    std::lock_guard<std::mutex> lock(mutex);
    seen = status;
    names = name_of_prefix;
  }
  // The observer's own endpoints are not foreign: it publishes no status of its own.
  names[participant->guid_prefix()] = "monitor (this process)";
  print_list(options.common.domain_id, seen, found, foreign_endpoints(endpoints, names));
  std::fflush(stdout);
  status_reader = {};
  participant.reset();
  if (!missing.empty()) {
    std::fprintf(stderr, "hil-monitor list: expectations not met within %g s (domain %d): %s\n",
                 wait_s, options.common.domain_id, missing.c_str());
    return Shutdown::requested() ? kExitInterrupted : kExitFailure;
  }
  if (seen.empty() && found.empty()) {
    std::fprintf(stderr, "hil-monitor: nothing seen on domain %d within %g s\n",
                 options.common.domain_id, wait_s);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-monitor: the testbench's topics, live (docs/monitor.md)"};
  NodeOptions options;
  add_common_options(app, options.common, kAllOptions);
  hdds::add_transport_extra_options(app, options.transport_extras);
  app.require_subcommand(1);
  double wait_s = 2.0, timeout_s = 10.0, duration_s = 0.0, window_s = 1.0;
  std::uint64_t count = 0;
  std::string topic;
  auto* list = app.add_subcommand("list", "participants and topics, discovered live");
  hil::monitor::add_bounded_option(list, "--wait-s", wait_s,
                                   "how long to listen before printing; with --expect or "
                                   "--expect-topic, the most it waits for them",
                                   0.1, 600.0);
  std::vector<std::string> expect, expect_topics;
  list->add_option("--expect", expect,
                   "print as soon as a status of each of these participants was seen (NAME,... or "
                   "repeated); exit 1 if one is missing after --wait-s")
      ->delimiter(',');
  list->add_option("--expect-topic", expect_topics,
                   "TOPIC[:W[:R]]: print as soon as at least W writers and R readers of TOPIC "
                   "were discovered (default 1 and 1; repeatable); exit 1 if not after --wait-s");
  auto* echo = app.add_subcommand("echo", "print the samples of a topic, with units");
  echo->add_option("topic", topic, "topic name, e.g. hil/plant/state")->required();
  echo->add_option("--count,-n", count, "stop after N samples (0 = until the timeout or ^C)");
  hil::monitor::add_bounded_option(echo, "--timeout-s", timeout_s,
                                   "stop after this long (0 = never)", 0.0, 1e6);
  auto* hz = app.add_subcommand("hz", "rate and inter-arrival jitter of a topic");
  hz->add_option("topic", topic, "topic name")->required();
  hil::monitor::add_bounded_option(hz, "--duration-s", duration_s,
                                   "stop after this long (0 = until ^C)", 0.0, 1e6,
                                   hil::monitor::ShowDefault::kNo);
  hz->add_option("--count,-n", count,
                 "stop after N samples (0 = no limit); exit 1 if fewer came by --duration-s");
  hil::monitor::add_bounded_option(hz, "--window-s", window_s, "length of each report's window",
                                   0.05, 600.0);
  double period_s = 0.5;
  bool plain = false;
  auto* watch = app.add_subcommand("watch", "the loop at a glance: latest values, rate, states");
  hil::monitor::add_bounded_option(watch, "--duration-s", duration_s,
                                   "stop after this long (0 = until ^C)", 0.0, 1e6,
                                   hil::monitor::ShowDefault::kNo);
  hil::monitor::add_bounded_option(watch, "--period-s", period_s, "refresh period", 0.05, 60.0);
  watch->add_flag("--plain", plain, "two lines per refresh instead of redrawing the screen");
  watch->add_option("--count,-n", count,
                    "stop after N full refreshes (0 = no limit): each with a newer step from all "
                    "three loop topics, a whole step in the metrics and a status from the clock "
                    "and every participant in the run's barrier; exit 1 if fewer by --duration-s");
  double metrics_window_s = 2.0;
  hil::monitor::add_bounded_option(watch, "--window-s", metrics_window_s,
                                   "window of the live control metrics", 0.01, 3600.0);
  const hil::monitor::Command more[] = {
      hil::monitor::add_record_command(app, options),
      hil::monitor::add_serve_command(app, options),
      hil::monitor::add_report_command(app),
  };
  if (const int status = parse_command_line(app, argc, argv); status >= 0) return status;
  Shutdown::install();
  // A monitor comes and goes while runs go on: over UDP its participant is retired, not deleted,
  // and the process ends without announcing its removal to the run's processes
  // (hil::common::exit_skipping_teardown says why).
  hdds::retire_participants_on_destroy();
  const int status = [&]() -> int {
    try {
      for (const auto& command : more) {
        if (command.subcommand->parsed()) return command.run();
      }
      if (list->parsed()) return run_list(options, wait_s, expect, expect_topics);
      if (echo->parsed()) return run_echo(options, topic, count, timeout_s);
      if (watch->parsed())
        return run_watch(options, duration_s, period_s, plain || !isatty(1), metrics_window_s,
                         count);
      return run_hz(options, topic, duration_s, window_s, count);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil-monitor: %s\n", e.what());
      return kExitFailure;
    }
  }();
  if (hdds::participants_retired()) exit_skipping_teardown(status);
  return status;
}
