// hil-monitor list: the participants (from their status) and topics (from discovery) on the
// domain, the endpoints of contract topics that belong to no participant of a run, and
// expectations (--expect, --expect-topic) met or not.
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <spdlog/fmt/fmt.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/monitor/format.hpp"
#include "hil/monitor/observer.hpp"
#include "live_commands.hpp"

namespace hil::monitor {

using namespace hil::common;

namespace {

namespace fdds = eprosima::fastdds::dds;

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

}  // namespace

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

}  // namespace hil::monitor
