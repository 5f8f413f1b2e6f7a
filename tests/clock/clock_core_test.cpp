// The clock master's logic (hil/clock/clock_core.hpp) driven in virtual time by a fake transport
// and fake participants: every sleep of the core advances the virtual clock and lets the
// participants answer what was published so far. Lockstep grants (W = 1 and W = 4: nobody is
// granted a step beyond completed + W, ticks per step), rejected acks, a failed step, pause and
// resume, --rtf pacing, a stalled and a dead participant, two processes in one role, the wait's
// timeout, an interrupt; real time: overruns charged to the participant that held the chain, to the
// clock for a tick it published late, a hard policy's abort.
#include "hil/clock/clock_core.hpp"

#include <algorithm>
#include <csignal>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

namespace {

using hil::clock::ClockCore;
using hil::clock::ClockSettings;
using hil::clock::LifecyclePhase;
using hil::clock::PeerStatus;
using hil::clock::StepAckSample;
using hil::clock::TickKind;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kUs = 1'000;

struct Tick {
  TickKind kind;
  std::uint64_t step;
  bool abort;
  std::int64_t at_ns;
};

class FakeTransport;

// Virtual time: a sleep moves the clock to its end and lets the world (the fake participants) act.
class FakeEnvironment : public hil::clock::ClockEnvironment {
 public:
  std::int64_t now_ns() override { return now_; }
  void sleep_until_ns(std::int64_t deadline) override {
    now_ = std::max(now_, deadline);
    if (const auto late = late_wakeups_.find(deadline); late != late_wakeups_.end()) {
      now_ += late->second;  // this wake-up comes late (the ticker descheduled)
    }
    if (world) world();
  }
  void sleep_for_ns(std::int64_t duration) override { sleep_until_ns(now_ + duration); }
  int take_pause_request() override {
    while (!pause_requests_.empty() && pause_requests_.front().first <= now_) {
      const int request = pause_requests_.front().second;
      pause_requests_.pop_front();
      return request;
    }
    return 0;
  }
  int interrupt_signal() override {
    return interrupt_at_ns_ >= 0 && now_ >= interrupt_at_ns_ ? SIGINT : 0;
  }

  void pause_at(std::int64_t t, int request) { pause_requests_.emplace_back(t, request); }
  void interrupt_at(std::int64_t t) { interrupt_at_ns_ = t; }
  void wake_late(std::int64_t deadline, std::int64_t by) { late_wakeups_[deadline] = by; }

  std::function<void()> world;

 private:
  std::int64_t now_ = 1'000 * kMs;
  std::deque<std::pair<std::int64_t, int>> pause_requests_;
  std::int64_t interrupt_at_ns_ = -1;
  std::map<std::int64_t, std::int64_t> late_wakeups_;
};

class FakeTransport : public hil::clock::ClockTransport {
 public:
  explicit FakeTransport(FakeEnvironment& env) : env_(env) {}
  void publish_tick(TickKind kind, std::uint64_t step, bool abort) override {
    ticks.push_back({kind, step, abort, env_.now_ns()});
    if (on_tick) on_tick(ticks.back());
  }
  void set_state(LifecyclePhase state, const std::string& message) override {
    states.emplace_back(state, message);
  }
  bool endpoints_matched() const override { return matched; }
  std::string matching_summary() const override { return "endpoint matching: fake"; }

  std::vector<Tick> steps() const {
    std::vector<Tick> out;
    for (const auto& t : ticks)
      if (t.kind == TickKind::kStep) out.push_back(t);
    return out;
  }
  bool has(TickKind kind) const {
    return std::any_of(ticks.begin(), ticks.end(), [&](const Tick& t) { return t.kind == kind; });
  }

  std::vector<Tick> ticks;
  std::vector<std::pair<LifecyclePhase, std::string>> states;
  bool matched = true;
  std::function<void(const Tick&)> on_tick;  // called with the core's lock held: record only

 private:
  FakeEnvironment& env_;
};

// The participants of a run as the clock sees them: heartbeats every 100 ms, and acks of the steps
// granted (lockstep) or ticked (real time) to the acknowledging ones.
struct FakePeer {
  std::string name;
  hil::common::GuidPrefix prefix{};  // its DDS participant (set by the harness: one per peer)
  std::int32_t pid = 100;
  bool alive = true;             // sends heartbeats
  bool acks = true;              // acknowledges steps
  std::int64_t stall_from = -1;  // acks stop at this step (lockstep)
  LifecyclePhase state = LifecyclePhase::kReady;
  std::int64_t acked = -1;
  std::uint64_t run_id = 0;  // 0: the run's
};

class Harness {
 public:
  explicit Harness(ClockSettings settings)
      : transport(env), window_(settings.window), settings_(std::move(settings)) {
    settings_.run_id = kRunId;
    for (const auto& name : settings_.required) {
      FakePeer peer{name};
      peer.prefix[0] = 0x01;
      peer.prefix[1] = 0x0f;
      peer.prefix[11] = static_cast<std::uint8_t>(peers.size() + 1);
      peers.push_back(peer);
    }
    env.world = [this] { act(); };
  }

  ClockCore& core() {
    if (!core_) {
      auto log = std::make_shared<spdlog::logger>("clock-test",
                                                  std::make_shared<spdlog::sinks::null_sink_mt>());
      core_ = std::make_unique<ClockCore>(settings_, transport, env, log);
    }
    return *core_;
  }
  FakePeer& peer(const std::string& name) {
    for (auto& p : peers)
      if (p.name == name) return p;
    throw std::runtime_error("no peer " + name);
  }

  // Heartbeats and acks for what the clock published so far.
  void act() {
    const std::int64_t now = env.now_ns();
    for (const auto& t : transport.ticks) {
      if (t.kind == TickKind::kStep) {
        granted_ = std::max<std::int64_t>(granted_, static_cast<std::int64_t>(t.step));
        running_ = true;
      }
      if (t.kind == TickKind::kStop) stopped_ = true;
    }
    if (now - last_heartbeat_ >= 100 * kMs) {
      last_heartbeat_ = now;
      heartbeat();
    }
    if (settings_.realtime || stopped_) return;
    // Lockstep: each acknowledging participant acks the next granted step (steps_per_wake of them).
    for (int n = 0; n < steps_per_wake; ++n) {
      for (auto& p : peers) {
        const auto& ack_names = core().acknowledging();
        if (!p.acks || std::find(ack_names.begin(), ack_names.end(), p.name) == ack_names.end())
          continue;
        if (p.acked >= granted_) continue;
        if (p.stall_from >= 0 && p.acked + 1 >= p.stall_from) continue;
        ++p.acked;
        // Cumulative acks (NodeRuntime::ack): a step below the known grant - floor(W/2) is done
        // but not published.
        if (cumulative && p.acked + window_ / 2 < granted_) continue;
        ++acks_sent;
        ack(p.name, static_cast<std::uint64_t>(p.acked));
        // The core may have granted more while handling the ack.
        for (const auto& t : transport.ticks)
          if (t.kind == TickKind::kStep)
            granted_ = std::max<std::int64_t>(granted_, static_cast<std::int64_t>(t.step));
      }
    }
  }

  // One status of every live peer.
  void heartbeat() {
    for (auto& p : peers) {
      if (!p.alive) continue;
      if (stopped_) {
        p.state = LifecyclePhase::kFinished;
      } else if (running_ && p.state == LifecyclePhase::kReady) {
        p.state = LifecyclePhase::kRunning;
      }
      PeerStatus s;
      s.name = p.name;
      s.run_id = p.run_id == 0 ? kRunId : p.run_id;
      s.state = p.state;
      s.host = "host";
      s.pid = p.pid;
      s.prefix = p.prefix;
      core().on_status(s);
    }
  }

  // The last step every acknowledging participant acknowledged, as the fake participants know it.
  std::int64_t completed() {
    std::int64_t c = std::numeric_limits<std::int64_t>::max();
    for (const auto& name : core().acknowledging()) c = std::min(c, peer(name).acked);
    return c;
  }

  // An ack naming `name`, from that peer's participant unless `from` says another one.
  void ack(const std::string& name, std::uint64_t step, bool ok = true,
           std::uint64_t run_id = kRunId, std::int64_t arrived = -1,
           std::optional<hil::common::GuidPrefix> from = std::nullopt) {
    StepAckSample a;
    for (const auto& p : peers) {
      if (p.name == name) a.prefix = p.prefix;
    }
    if (from) a.prefix = *from;
    a.guid[11] = a.prefix[11];
    a.participant = name;
    a.run_id = run_id;
    a.step = step;
    a.ok = ok;
    a.writer = [name] { return "writer-of-" + name; };
    core().on_ack(a, arrived >= 0 ? arrived : env.now_ns());
  }

  static constexpr std::uint64_t kRunId = 42;
  FakeEnvironment env;
  FakeTransport transport;
  std::vector<FakePeer> peers;
  int steps_per_wake = 1000;
  bool cumulative = false;
  int acks_sent = 0;

 private:
  const std::int64_t window_;
  ClockSettings settings_;
  std::unique_ptr<ClockCore> core_;
  std::int64_t granted_ = -1;
  bool running_ = false;
  bool stopped_ = false;
  std::int64_t last_heartbeat_ = -1'000 * kMs;
};

ClockSettings lockstep(std::uint64_t steps, std::int64_t window) {
  ClockSettings s;
  s.steps = steps;
  s.dt_ns = 10 * kMs;
  s.domain_id = 7;
  s.required = {"actuator", "controller", "plant", "recorder"};
  s.window = window;
  return s;
}

// With a window and the recorder, the recorder alone (its ack of k waits for state k + 1); with
// W = 1, the plant too (its ack is the shorter path to the next tick); without the plant, everyone.
TEST(ClockCoreLockstep, AcknowledgingAreTheEndsOfTheChain) {
  Harness h(lockstep(10, 4));
  EXPECT_EQ(h.core().acknowledging(), (std::vector<std::string>{"recorder"}));
  Harness h1(lockstep(10, 1));
  EXPECT_EQ(h1.core().acknowledging(), (std::vector<std::string>{"plant", "recorder"}));
  ClockSettings no_recorder = lockstep(10, 4);
  no_recorder.required = {"actuator", "controller", "plant"};
  Harness h3(no_recorder);
  EXPECT_EQ(h3.core().acknowledging(), (std::vector<std::string>{"plant"}));
  ClockSettings no_plant = lockstep(10, 4);
  no_plant.required = {"actuator", "controller"};
  Harness h2(no_plant);
  EXPECT_EQ(h2.core().acknowledging(), (std::vector<std::string>{"actuator", "controller"}));
}

// W = 1: one tick per step, tick k only after every acknowledging participant acked k - 1.
TEST(ClockCoreLockstep, WindowOneTicksEachStepAfterTheLastCompleted) {
  Harness h(lockstep(50, 1));
  h.steps_per_wake = 1;
  std::int64_t completed = -1;
  std::vector<std::uint64_t> order;
  h.transport.on_tick = [&](const Tick& t) {
    if (t.kind != TickKind::kStep) return;
    completed = h.completed();
    EXPECT_EQ(static_cast<std::int64_t>(t.step), completed + 1) << "tick " << t.step;
    order.push_back(t.step);
  };
  EXPECT_EQ(h.core().run(), 0);
  ASSERT_EQ(order.size(), 50u);
  for (std::uint64_t k = 0; k < 50; ++k) EXPECT_EQ(order[k], k);
  ASSERT_FALSE(h.transport.ticks.empty());
  EXPECT_EQ(h.transport.ticks.back().kind, TickKind::kStop);
  EXPECT_FALSE(h.transport.ticks.back().abort);
  EXPECT_EQ(h.transport.states.back().first, LifecyclePhase::kFinished);
}

// W = 4: never more than W steps granted beyond the last completed one, a tick every other step,
// and the last grant is the last step.
TEST(ClockCoreLockstep, WindowFourGrantsAheadAndHalvesTheTicks) {
  const std::int64_t window = 4;
  Harness h(lockstep(100, window));
  h.steps_per_wake = 1;
  h.transport.on_tick = [&](const Tick& t) {
    if (t.kind != TickKind::kStep) return;
    const std::int64_t completed = h.completed();
    EXPECT_LE(static_cast<std::int64_t>(t.step), completed + window) << "tick " << t.step;
    EXPECT_LE(t.step, 99u);
  };
  EXPECT_EQ(h.core().run(), 0);
  const auto steps = h.transport.steps();
  ASSERT_GE(steps.size(), 2u);
  EXPECT_EQ(steps.front().step, 0u);
  EXPECT_EQ(steps[1].step, 3u);  // the window's first grant: completed (-1) + 4
  EXPECT_EQ(steps.back().step, 99u);
  for (std::size_t i = 1; i < steps.size(); ++i) EXPECT_GT(steps[i].step, steps[i - 1].step);
  // About one tick per two steps (0, 3, 5, 7, ..., 99).
  EXPECT_EQ(steps.size(), 50u);
  EXPECT_EQ(h.peer("recorder").acked, 99);
}

// Cumulative acks (only k >= g - floor(W/2) published) keep every window moving to the end, for
// every W, with fewer acks than steps and the same grants as an ack per step.
TEST(ClockCoreLockstep, CumulativeAcksKeepTheWindowMoving) {
  for (const std::int64_t window : {2, 3, 4, 5, 6}) {
    Harness h(lockstep(200, window));
    h.steps_per_wake = 1;
    h.cumulative = true;
    EXPECT_EQ(h.core().run(), 0) << "W = " << window << ": " << h.core().abort_reason();
    EXPECT_EQ(h.transport.steps().back().step, 199u) << "W = " << window;
    // From W = 4 on, the half window spans two steps: about one ack in two.
    if (window >= 4) {
      EXPECT_LE(h.acks_sent, 120) << "W = " << window;
    }
    // And the window still slides as with an ack per step: the grant waits for k = g - floor(W/2),
    // never for the end of the window.
    Harness every(lockstep(200, window));
    every.steps_per_wake = 1;
    EXPECT_EQ(every.core().run(), 0);
    EXPECT_EQ(h.transport.steps().size(), every.transport.steps().size()) << "W = " << window;
  }
}

TEST(ClockCoreLockstep, AcksOutsideTheGrantOrOfAnotherRunAreNotCounted) {
  Harness h(lockstep(20, 1));  // plant and recorder acknowledge
  h.env.world = nullptr;       // no automatic participants: this test sends everything itself
  h.heartbeat();               // who is who (the wait for READY)
  h.core().start();
  ASSERT_EQ(h.transport.steps().size(), 1u);  // tick 0
  h.ack("plant", 0, true, /*run_id=*/7);      // another run
  h.ack("plant", 3);                          // not granted
  h.ack("ghost", 0);                          // not in the barrier
  h.ack("plant", 0);
  EXPECT_EQ(h.transport.steps().size(), 1u) << "the recorder has not acked step 0";
  h.ack("plant", 0);  // a repeat
  h.ack("recorder", 0);
  ASSERT_EQ(h.transport.steps().size(), 2u);
  EXPECT_EQ(h.transport.steps().back().step, 1u);
}

TEST(ClockCoreLockstep, AnAckFromAnotherParticipantThanTheOneItNamesIsForeign) {
  Harness h(lockstep(20, 1));
  h.env.world = nullptr;
  h.heartbeat();
  h.core().start();
  ASSERT_EQ(h.transport.steps().size(), 1u);
  hil::common::GuidPrefix stranger{};
  stranger[11] = 0xEE;
  // A stranger acks step 0 for both acknowledging participants: nothing completes.
  h.ack("plant", 0, true, Harness::kRunId, -1, stranger);
  h.ack("recorder", 0, true, Harness::kRunId, -1, stranger);
  EXPECT_EQ(h.transport.steps().size(), 1u) << "a foreign ack completed a step";
  const auto counts = h.core().rejections().by_reason();
  EXPECT_EQ(counts[static_cast<std::size_t>(hil::common::RejectReason::kForeignWriter)], 2u);
  EXPECT_EQ(h.core().rejections().foreign_writers(), 1u);
  // The run's own acks still do.
  h.ack("plant", 0);
  h.ack("recorder", 0);
  ASSERT_EQ(h.transport.steps().size(), 2u);
}

TEST(ClockCoreLockstep, AFailedStepAbortsNamingTheParticipant) {
  Harness h(lockstep(20, 1));
  h.peer("plant").stall_from = 5;
  h.env.world = [&] {
    h.act();
    if (h.peer("plant").acked == 4 && !h.transport.has(TickKind::kStop)) {
      h.ack("plant", 5, /*ok=*/false);
    }
  };
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(), "plant could not compute step 5");
  EXPECT_TRUE(h.transport.ticks.back().kind == TickKind::kStop && h.transport.ticks.back().abort);
  EXPECT_EQ(h.transport.states.back().first, LifecyclePhase::kError);
}

// Paused: no step is granted, whatever completes meanwhile; resumed: the run goes on to the end.
TEST(ClockCoreLockstep, PauseStopsTheGrantsAndResumeContinues) {
  Harness h(lockstep(400, 4));
  h.steps_per_wake = 1;
  const std::int64_t t_pause = h.env.now_ns() + 50 * kMs;
  const std::int64_t t_resume = t_pause + 300 * kMs;
  h.env.pause_at(t_pause, +1);
  h.env.pause_at(t_resume, -1);
  EXPECT_EQ(h.core().run(), 0);
  const auto& ticks = h.transport.ticks;
  const auto pause = std::find_if(ticks.begin(), ticks.end(),
                                  [](const Tick& t) { return t.kind == TickKind::kPause; });
  const auto resume = std::find_if(ticks.begin(), ticks.end(),
                                   [](const Tick& t) { return t.kind == TickKind::kResume; });
  ASSERT_NE(pause, ticks.end());
  ASSERT_NE(resume, ticks.end());
  EXPECT_GE(pause->at_ns, t_pause);
  EXPECT_GE(resume->at_ns, t_resume);
  for (auto it = pause; it != resume; ++it) EXPECT_NE(it->kind, TickKind::kStep);
  EXPECT_EQ(h.transport.steps().back().step, 399u);
  EXPECT_EQ(h.peer("recorder").acked, 399);
}

// --rtf 1: step k is granted no earlier than k dt after the start, one step at a time.
TEST(ClockCoreLockstep, RealTimeFactorPacesTheGrants) {
  ClockSettings s = lockstep(30, 4);
  s.rtf = 1.0;
  Harness h(s);
  EXPECT_EQ(h.core().window(), 1);
  EXPECT_EQ(h.core().run(), 0);
  const auto steps = h.transport.steps();
  ASSERT_EQ(steps.size(), 30u);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    EXPECT_EQ(steps[k].step, k);
    EXPECT_GE(steps[k].at_ns - steps[0].at_ns, static_cast<std::int64_t>(k) * 10 * kMs);
  }
}

TEST(ClockCoreLockstep, AStalledParticipantTimesOutNamingIt) {
  ClockSettings s = lockstep(100, 4);
  s.step_timeout_s = 2.0;
  Harness h(s);
  h.peer("recorder").stall_from = 10;
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(),
            "step 10 not completed within 2 s: no acknowledgement from recorder");
}

TEST(ClockCoreLockstep, ADeadParticipantIsLostNamingItsProcess) {
  Harness h(lockstep(100000, 4));
  h.steps_per_wake = 1;
  h.env.world = [&] {
    if (h.peer("recorder").acked == 20) h.peer("actuator").alive = false;
    h.act();
  };
  EXPECT_EQ(h.core().run(), 1);
  const std::string reason = h.core().abort_reason();
  EXPECT_EQ(reason.rfind("actuator lost: no heartbeat for ", 0), 0u) << reason;
  EXPECT_NE(reason.find("(pid 100 on host)"), std::string::npos) << reason;
}

TEST(ClockCoreLockstep, AnErrorStatusAbortsTheRun) {
  Harness h(lockstep(100000, 4));
  h.env.world = [&] {
    h.act();
    if (h.peer("recorder").acked > 50) {
      PeerStatus s;
      s.name = "controller";
      s.run_id = Harness::kRunId;
      s.state = LifecyclePhase::kError;
      s.message = "guard tripped";
      s.host = "host";
      s.pid = 100;
      s.prefix = h.peer("controller").prefix;
      h.core().on_status(s);
    }
  };
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(), "controller reported an error: guard tripped");
}

TEST(ClockCoreLockstep, AnInterruptEndsTheRunWith130) {
  Harness h(lockstep(100000, 4));
  h.steps_per_wake = 1;
  h.env.interrupt_at(h.env.now_ns() + 100 * kMs);
  EXPECT_EQ(h.core().run(), 130);
  EXPECT_EQ(h.core().abort_reason(), "interrupted by signal 2");
  EXPECT_TRUE(h.transport.ticks.back().kind == TickKind::kStop && h.transport.ticks.back().abort);
}

// --- the wait for READY ---

TEST(ClockCoreWait, TwoProcessesInOneRoleAreRefusedNamingBoth) {
  Harness h(lockstep(10, 4));
  h.env.world = [&] {
    h.act();
    PeerStatus second;
    second.name = "plant";
    second.run_id = Harness::kRunId;
    second.state = LifecyclePhase::kReady;
    second.host = "rig-pc";
    second.pid = 200;
    second.prefix[11] = 0xEE;
    h.core().on_status(second);
  };
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(),
            "two participants named plant in this run: pid 100 on host (participant "
            "01.0f.00.00.00.00.00.00.00.00.00.03) and pid 200 on rig-pc (participant "
            "00.00.00.00.00.00.00.00.00.00.00.ee) (stop one of them)");
  EXPECT_TRUE(h.transport.steps().empty()) << "no step may be granted";
}

TEST(ClockCoreWait, AForgedStatusWithTheSamePidIsASecondParticipant) {
  // A stranger copies the plant's pid and host into its status: its GUID prefix still differs.
  Harness h(lockstep(10, 4));
  h.env.world = [&] {
    h.act();
    PeerStatus forged;
    forged.name = "plant";
    forged.run_id = Harness::kRunId;
    forged.state = LifecyclePhase::kReady;
    forged.host = "host";
    forged.pid = 100;
    forged.prefix[11] = 0xEE;
    h.core().on_status(forged);
  };
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_NE(h.core().abort_reason().find("two participants named plant in this run"),
            std::string::npos)
      << h.core().abort_reason();
  EXPECT_TRUE(h.transport.steps().empty()) << "no step may be granted";
}

TEST(ClockCoreWait, TimesOutNamingTheMissingParticipant) {
  ClockSettings s = lockstep(10, 4);
  s.wait_timeout_s = 3.0;
  Harness h(s);
  h.peer("controller").alive = false;
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(),
            "required participants did not become ready within 3 s: waiting for controller (not "
            "seen on domain 7: is it started, with this --domain and a transport that reaches this "
            "one?)");
  EXPECT_TRUE(h.transport.steps().empty());
  ASSERT_FALSE(h.transport.ticks.empty());
  EXPECT_EQ(h.transport.ticks.back().kind, TickKind::kStop);
}

TEST(ClockCoreWait, WaitsForTheEndpointsToMatch) {
  ClockSettings s = lockstep(10, 4);
  s.wait_timeout_s = 1.0;
  Harness h(s);
  h.transport.matched = false;
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_EQ(h.core().abort_reason(),
            "required participants did not become ready within 1 s: endpoint matching: fake");
}

TEST(ClockCoreWait, StatusesOfAnotherRunAreIgnored) {
  ClockSettings s = lockstep(10, 4);
  s.wait_timeout_s = 1.0;
  Harness h(s);
  h.peer("plant").run_id = 99;  // a stale plant of another run on this domain
  EXPECT_EQ(h.core().run(), 1);
  EXPECT_NE(h.core().abort_reason().find("waiting for plant (not seen"), std::string::npos)
      << h.core().abort_reason();
}

// --- real time ---

// Each tick's chain: the controller finishes 300 us after the tick, the actuator 50 us later, the
// plant 50 us after that; a participant can be held until a given time (a stall).
class RealtimeWorld {
 public:
  explicit RealtimeWorld(Harness& h) : h_(h) {}
  void hold(const std::string& name, std::uint64_t from, std::uint64_t to, std::int64_t until) {
    holds_.push_back({name, from, to, until});
  }
  void act() {
    h_.act();  // heartbeats
    const std::int64_t now = h_.env.now_ns();
    for (const auto& t : h_.transport.ticks) {
      if (t.kind != TickKind::kStep || answered_.count(t.step) != 0u) continue;
      std::int64_t done = t.at_ns;
      for (const char* name : {"controller", "actuator", "plant"}) {
        done += std::string(name) == "controller" ? 300 * kUs : 50 * kUs;
        for (const auto& hold : holds_) {
          if (hold.name == name && t.step >= hold.from && t.step <= hold.to)
            done = std::max(done, hold.until);
        }
        // A participant does its steps in order.
        done = std::max(done, last_done_[name]);
        last_done_[name] = done;
        pending_.emplace(done, Pending{name, t.step});
      }
      answered_.insert(t.step);
    }
    // Deliver, in arrival order, what has arrived by now, stamped with its arrival time.
    while (!pending_.empty() && pending_.begin()->first <= now) {
      const auto [at, p] = *pending_.begin();
      pending_.erase(pending_.begin());
      h_.ack(p.name, p.step, true, Harness::kRunId, at);
    }
  }

 private:
  struct Hold {
    std::string name;
    std::uint64_t from, to;
    std::int64_t until;
  };
  struct Pending {
    std::string name;
    std::uint64_t step;
  };
  Harness& h_;
  std::vector<Hold> holds_;
  std::multimap<std::int64_t, Pending> pending_;  // by arrival time, then in order of sending
  std::map<std::string, std::int64_t> last_done_;
  std::set<std::uint64_t> answered_;
};

ClockSettings realtime(std::uint64_t steps) {
  ClockSettings s;
  s.steps = steps;
  s.dt_ns = 1 * kMs;
  s.domain_id = 7;
  s.required = {"actuator", "controller", "plant"};
  s.realtime = true;
  return s;
}

std::map<std::string, std::uint64_t> overruns(const ClockCore& core) {
  std::map<std::string, std::uint64_t> out;
  for (const auto& [name, count] : core.timing().overruns) out[name] = count;
  return out;
}

// Drives a real-time run on this thread: wait, start, the ticker to its last deadline, supervise.
// `before_ticker` gets the first deadline t0 (the ticker's start + 1 ms).
int run_realtime(Harness& h, const std::function<void(std::int64_t)>& before_ticker = {}) {
  if (!h.core().wait_until_ready()) return h.core().finish_with_error();
  h.core().start();
  if (before_ticker) before_ticker(h.env.now_ns() + 1 * kMs);
  h.core().run_ticker();
  return h.core().supervise();
}

TEST(ClockCoreRealtime, AnOnTimeChainHasNoOverruns) {
  Harness h(realtime(200));
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(run_realtime(h), 0);
  EXPECT_EQ(h.core().timing().total_overruns, 0u);
  EXPECT_EQ(h.transport.steps().size(), 200u);
  EXPECT_EQ(overruns(h.core()).count("clock"), 0u) << "the clock's slot is listed only if used";
}

// The controller held steps 10..14 until just after tick 15 was due: five deadlines (11..15)
// found its step unfinished, each charged to it; the actuator and plant, waiting for it, are not.
TEST(ClockCoreRealtime, AStallIsChargedToTheParticipantThatHeldTheChain) {
  Harness h(realtime(100));
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(
      run_realtime(
          h, [&](std::int64_t t0) { world.hold("controller", 10, 14, t0 + 15 * kMs + 100 * kUs); }),
      0);
  const auto o = overruns(h.core());
  EXPECT_EQ(o.at("controller"), 5u);
  EXPECT_EQ(o.at("actuator"), 0u);
  EXPECT_EQ(o.at("plant"), 0u);
  EXPECT_EQ(h.core().timing().total_overruns, 5u);
  EXPECT_EQ(h.transport.steps().size(), 100u) << "real time ticks every step whatever the acks";
}

// The ticker woke 0.8 ms late for tick 20: the chain had 0.2 ms for step 20 before tick 21 was
// due, so that overrun is the clock's, not the controller's.
TEST(ClockCoreRealtime, ATickPublishedLateIsChargedToTheClock) {
  Harness h(realtime(60));
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(run_realtime(h, [&](std::int64_t t0) { h.env.wake_late(t0 + 20 * kMs, 800 * kUs); }),
            0);
  const auto o = overruns(h.core());
  EXPECT_EQ(o.at("clock"), 1u);
  EXPECT_EQ(o.at("controller"), 0u);
  EXPECT_EQ(h.core().timing().total_overruns, 1u);
}

// The ticker wakes 0.6 ms late for the deadline of tick 21; the controller finished step 20 0.2 ms
// after that deadline. By the time the ticker looks, the ack is there, but it arrived late: an
// overrun of the controller (judged by arrival times, not by what the ticker finds when it runs).
TEST(ClockCoreRealtime, OverrunsAreJudgedByWhenTheAcksArrivedNotWhenTheTickerLooks) {
  Harness h(realtime(60));
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(run_realtime(h,
                         [&](std::int64_t t0) {
                           world.hold("controller", 20, 20, t0 + 21 * kMs + 200 * kUs);
                           h.env.wake_late(t0 + 21 * kMs, 600 * kUs);
                         }),
            0);
  const auto o = overruns(h.core());
  EXPECT_EQ(o.at("controller"), 1u);
  EXPECT_EQ(o.count("clock"), 0u);
  EXPECT_EQ(h.core().timing().total_overruns, 1u);
}

TEST(ClockCoreRealtime, AHardPolicyAbortsAtTheOverrunNamingTheStep) {
  ClockSettings s = realtime(100);
  s.hard_after["plant"] = 3;
  Harness h(s);
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(run_realtime(h, [&](std::int64_t t0) { world.hold("plant", 30, 30, t0 + 40 * kMs); }),
            1);
  EXPECT_EQ(h.core().abort_reason(),
            "plant overran step 32 (overrun policy hard:3, 3 consecutive overruns): not finished "
            "when tick 33 was due (1000 us per step)");
  EXPECT_EQ(overruns(h.core()).at("plant"), 3u);
  EXPECT_TRUE(h.transport.ticks.back().kind == TickKind::kStop && h.transport.ticks.back().abort);
}

// The actuator never finishes step 40: the ticker ticks on to the last step, and the watchdog ends
// the run naming the actuator (the controller, ahead of it, is not the one holding the chain).
TEST(ClockCoreRealtime, NoProgressForTheStepTimeoutNamesWhoHoldsTheChain) {
  ClockSettings s = realtime(2000);
  s.step_timeout_s = 0.5;
  Harness h(s);
  RealtimeWorld world(h);
  h.env.world = [&] { world.act(); };
  EXPECT_EQ(
      run_realtime(
          h, [&](std::int64_t t0) { world.hold("actuator", 40, 40, t0 + 3600 * 1000 * kMs); }),
      1);
  EXPECT_EQ(h.core().abort_reason(),
            "step 40 not completed within 0.5 s: actuator has not finished it");
  EXPECT_GT(overruns(h.core()).at("actuator"), 1000u);
  EXPECT_EQ(overruns(h.core()).at("controller"), 0u);
}

}  // namespace
