// The parts of judge.cpp's judgement that its files share (internal to hil-rig-check): the
// context every item is judged in, the helpers the items word their reasons with, and the items,
// one function each (judge_participant.cpp: 1-3, judge_samples.cpp: 4-6, judge_stops.cpp: 7-9,
// judge.cpp: 10).
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "judge.hpp"

namespace hil::rig_check::judging {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kHeartbeatGapLimitNs = 500 * kMs;  // the clock's peer_lost
constexpr std::int64_t kFinishWithinNs = 2000 * kMs;
constexpr std::int64_t kExitWithinNs = 5000 * kMs;
constexpr std::int64_t kContractLeaseNs = 200 * kMs;  // docs/rig-integration.md "QoS"

std::string ms(std::int64_t ns);
std::string lease_text(std::int64_t lease_ns);
std::string join(const std::vector<std::string>& parts, const char* separator = ", ");
const char* state_name(hil::LifecycleState state);
const char* mode_name(hil::ParticipationMode mode);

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
          const RunFacts& r);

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

// An item (its number and key), and its result with the reason.
Item make(int number, const char* key);
Item& pass(Item& item, std::string reason);
Item& fail(Item& item, std::string reason);
Item& skip(Item& item, std::string reason);

// The items, in their order (docs/rig-check.md).
Item discovery(const Context& c);    // 1
Item heartbeat(const Context& c);    // 2
Item qos(const Context& c);          // 3
Item stamps(const Context& c);       // 4
Item ranges(const Context& c);       // 5
Item rate(const Context& c);         // 6
Item stop(const Context& c);         // 7
Item stale_input(const Context& c);  // 8
Item safe_state(const Context& c);   // 9
Item run_item(const Context& c);     // 10

}  // namespace hil::rig_check::judging
