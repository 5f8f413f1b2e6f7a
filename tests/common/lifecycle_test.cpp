// The participant lifecycle (hil/common/lifecycle.hpp) under every order of its events: the
// configuration, the peers matched, tick 0 and the stop (and pause, resume and failure). The defect
// it guards against: a late READY (peers matched after tick 0) overwrote RUNNING and froze a
// free-running rig for the rest of the run.
#include "hil/common/lifecycle.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

using hil::common::Lifecycle;
using hil::common::LifecycleEvent;
using hil::common::LifecyclePhase;
using E = LifecycleEvent;
using P = LifecyclePhase;

std::string describe(const std::vector<E>& events) {
  std::string out;
  for (const E e : events) out += std::string(out.empty() ? "" : ", ") + to_string(e);
  return out;
}

// Replays `events`, checking the invariants after every one; returns the final phase.
P replay(const std::vector<E>& events) {
  Lifecycle machine;
  bool configured = false, matched = false, started = false, ended = false;
  P end_phase = P::kStarting;
  for (const E e : events) {
    const auto t = machine.apply(e);
    const std::string where = describe(events) + " at " + to_string(e);
    EXPECT_EQ(t.to, machine.phase()) << where;
    if (!t.legal) {
      EXPECT_EQ(t.from, t.to) << where;
    }
    if (!ended) {
      switch (e) {
        case E::kConfigured:
          configured = true;
          break;
        case E::kPeersMatched:
          matched = matched || configured;
          break;
        case E::kStarted:
          started = started || configured;
          break;
        case E::kStopped:
          ended = true;
          end_phase = P::kFinished;
          break;
        case E::kFailed:
          ended = true;
          end_phase = P::kError;
          break;
        default:
          break;
      }
    }
    const P p = machine.phase();
    if (ended) {
      EXPECT_EQ(p, end_phase) << where << ": the first stop or failure decides, and it is final";
      continue;
    }
    // Once the run started, it never goes back to STARTING or READY.
    if (started) {
      EXPECT_TRUE(p == P::kRunning || p == P::kPaused) << where << ": " << to_string(p);
    } else if (configured && matched) {
      EXPECT_EQ(p, P::kReady) << where;
    } else {
      EXPECT_EQ(p, P::kStarting) << where;
    }
    EXPECT_EQ(machine.started(), started) << where;
    EXPECT_EQ(machine.configured(), configured) << where;
  }
  return machine.phase();
}

TEST(Lifecycle, EveryOrderOfConfigPeersTickAndStop) {
  std::vector<E> events = {E::kConfigured, E::kPeersMatched, E::kStarted, E::kStopped};
  std::sort(events.begin(), events.end());
  int orders = 0;
  do {
    ++orders;
    EXPECT_EQ(replay(events), P::kFinished) << describe(events);
  } while (std::next_permutation(events.begin(), events.end()));
  EXPECT_EQ(orders, 24);
}

TEST(Lifecycle, EveryOrderWithoutStopEndsRunningOnceStarted) {
  // The reported race: tick 0 (RUNNING) first, then the peers matched (READY) must not win.
  std::vector<E> events = {E::kConfigured, E::kPeersMatched, E::kStarted};
  std::sort(events.begin(), events.end());
  do {
    const P end = replay(events);
    const auto at = [&](E e) { return std::find(events.begin(), events.end(), e); };
    if (at(E::kStarted) > at(E::kConfigured)) {
      EXPECT_EQ(end, P::kRunning) << describe(events);
    } else if (at(E::kPeersMatched) > at(E::kConfigured)) {
      // A tick before the configuration belongs to no run this participant knows: ignored.
      EXPECT_EQ(end, P::kReady) << describe(events);
    } else {
      // Nor does a match before it (the node checks its peers only once configured).
      EXPECT_EQ(end, P::kStarting) << describe(events);
    }
  } while (std::next_permutation(events.begin(), events.end()));
}

TEST(Lifecycle, EveryOrderOfSixEventsKeepsTheInvariants) {
  // 720 orders of config, peers, tick 0, pause, resume and failure/stop: replay() checks the
  // invariants after every event.
  for (const E last : {E::kStopped, E::kFailed}) {
    std::vector<E> events = {E::kConfigured, E::kPeersMatched, E::kStarted,
                             E::kPaused,     E::kResumed,      last};
    std::sort(events.begin(), events.end());
    int orders = 0;
    do {
      ++orders;
      EXPECT_EQ(replay(events), last == E::kStopped ? P::kFinished : P::kError) << describe(events);
    } while (std::next_permutation(events.begin(), events.end()));
    EXPECT_EQ(orders, 720);
  }
}

TEST(Lifecycle, LateReadyAfterTickZeroIsLegalButChangesNothing) {
  Lifecycle m;
  m.apply(E::kConfigured);
  EXPECT_EQ(m.apply(E::kStarted).to, P::kRunning);
  const auto late = m.apply(E::kPeersMatched);
  EXPECT_TRUE(late.legal);
  EXPECT_FALSE(late.changed());
  EXPECT_EQ(m.phase(), P::kRunning);
}

TEST(Lifecycle, PauseAndResume) {
  Lifecycle m;
  m.apply(E::kConfigured);
  m.apply(E::kPeersMatched);
  EXPECT_FALSE(m.apply(E::kPaused).legal) << "no pause before the start";
  EXPECT_EQ(m.phase(), P::kReady);
  m.apply(E::kStarted);
  EXPECT_FALSE(m.apply(E::kResumed).legal) << "no resume while running";
  EXPECT_EQ(m.apply(E::kPaused).to, P::kPaused);
  EXPECT_FALSE(m.apply(E::kStarted).legal) << "a repeated tick 0 does not resume";
  EXPECT_EQ(m.phase(), P::kPaused);
  EXPECT_EQ(m.apply(E::kResumed).to, P::kRunning);
}

TEST(Lifecycle, EndIsFinal) {
  for (const E end : {E::kStopped, E::kFailed}) {
    Lifecycle m;
    m.apply(E::kConfigured);
    m.apply(end);
    const P final_phase = m.phase();
    for (const E e : {E::kConfigured, E::kPeersMatched, E::kStarted, E::kPaused, E::kResumed,
                      E::kStopped, E::kFailed}) {
      EXPECT_FALSE(m.apply(e).legal) << to_string(e);
      EXPECT_EQ(m.phase(), final_phase);
    }
  }
}

TEST(Lifecycle, StopBeforeConfigurationFinishes) {
  // A participant stopped while still waiting (the clock gave up) ends FINISHED, not READY later.
  Lifecycle m;
  EXPECT_EQ(m.apply(E::kStopped).to, P::kFinished);
  EXPECT_FALSE(m.apply(E::kConfigured).legal);
}

}  // namespace
