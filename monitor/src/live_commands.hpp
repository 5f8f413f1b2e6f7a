// The live subcommands of hil-monitor (main.cpp registers them; internal to hil-monitor): list,
// echo, hz and watch, one file each, and what they share (live_topics.cpp): the contract's topics,
// each with a subscriber that hands over its samples as text, and a sleep that ^C ends.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hil/common/dds/participant.hpp"
#include "hil/framework/node.hpp"

namespace hil::monitor {

namespace hdds = common::dds;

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

struct TopicEntry {
  const char* type;
  Subscribe subscribe;
};

// The contract's topics (docs/topics.md), by name. Readers ask for what the writers offer.
const std::map<std::string, TopicEntry>& known_topics();
// Their names, for a message: "hil/clock/ack, hil/clock/control, ...".
std::string known_list();
// The topic's entry, or nullptr with a message on stderr naming the known topics.
const TopicEntry* find_topic(const std::string& topic);
// Sleeps `total`, in steps of 10 ms; false if a shutdown was requested before the end.
bool sleep_interruptible(std::chrono::milliseconds total);

// The subcommands; each returns the process's exit status.
int run_list(const common::NodeOptions& options, double wait_s,
             const std::vector<std::string>& expect, const std::vector<std::string>& expect_topics);
int run_echo(const common::NodeOptions& options, const std::string& topic, std::uint64_t count,
             double timeout_s);
int run_hz(const common::NodeOptions& options, const std::string& topic, double duration_s,
           double window_s, std::uint64_t count);
int run_watch(const common::NodeOptions& options, double duration_s, double period_s, bool plain,
              double window_s, std::uint64_t count);

}  // namespace hil::monitor
