// The step protocol without DDS (hil/common/protocol/), driven in virtual time: the stamp checks,
// the input schedule of every step mode, the ack rule, the rig's period clock and the watchdogs.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "hil/common/names.hpp"
#include "hil/common/protocol/stamp.hpp"
#include "hil/common/protocol/step_schedule.hpp"
#include "hil/common/protocol/watchdog.hpp"

namespace {

using namespace hil::common;
using namespace hil::common::protocol;

constexpr std::int64_t kDt = 1'000'000;  // 1 ms
constexpr std::uint64_t kRun = 42;

Stamp stamp(std::uint64_t step, std::uint64_t run = kRun) {
  return Stamp{run, step, static_cast<std::int64_t>(step) * kDt};
}

// A sample is its step number here: what the schedule hands to a step is checked by value.
struct Sample {
  std::uint64_t value = 0;
};

// A schedule and a log of the steps it ran: (k, the sample's value, the arrival time).
struct Harness {
  explicit Harness(StepMode mode, std::uint64_t steps = 1000, std::uint64_t first_latest = 0,
                   bool producer_barrier = false)
      : schedule(settings(mode, steps, first_latest, producer_barrier)) {}
  static ScheduleSettings settings(StepMode mode, std::uint64_t steps, std::uint64_t first_latest,
                                   bool producer_barrier) {
    ScheduleSettings s;
    s.mode = mode;
    s.run_id = kRun;
    s.dt_ns = kDt;
    s.steps = steps;
    s.first_latest_step = first_latest;
    s.producer_stamps_barrier = producer_barrier;
    return s;
  }
  // A sample of step k with value v, arriving at t: checked, accepted, the ready steps run.
  StampVerdict offer(std::uint64_t k, std::uint64_t v, std::int64_t t = 0) {
    const StampVerdict verdict = schedule.check(stamp(k));
    if (verdict.ok()) {
      schedule.accept(Sample{v}, k, t);
      run();
    }
    return verdict;
  }
  void tick(std::uint64_t k) {
    schedule.tick(k);
    run();
  }
  void run() {
    schedule.run_ready([this](std::uint64_t k, const Sample& s, std::int64_t arrival) {
      ran.push_back({k, s.value, arrival});
    });
  }
  struct Ran {
    std::uint64_t k, value;
    std::int64_t arrival;
    bool operator==(const Ran& o) const {
      return k == o.k && value == o.value && arrival == o.arrival;
    }
  };
  StepSchedule<Sample> schedule;
  std::vector<Ran> ran;
};

TEST(common_protocol, BarrierStampChecksRunStepAndTime) {
  EXPECT_TRUE(check_barrier_stamp(stamp(3), kRun, kDt, 3).ok());
  EXPECT_TRUE(check_barrier_stamp(stamp(3), kRun, kDt, std::nullopt).ok());
  const StampVerdict other = check_barrier_stamp(stamp(3, 7), kRun, kDt, 3);
  EXPECT_EQ(other.kind(), StampVerdict::Kind::kOtherRun);
  EXPECT_EQ(other.reason(), RejectReason::kOtherRun);
  EXPECT_EQ(other.why(), "run 7, expected 42");
  const StampVerdict behind = check_barrier_stamp(stamp(2), kRun, kDt, 3);
  EXPECT_EQ(behind.why(), "step 2, expected 3");
  EXPECT_EQ(behind.reason(), RejectReason::kStep);
  EXPECT_FALSE(behind.writer_ahead());
  const StampVerdict ahead = check_barrier_stamp(stamp(5), kRun, kDt, 3);
  EXPECT_TRUE(ahead.writer_ahead());
  Stamp wrong_time = stamp(3);
  wrong_time.t_ns += 1;  // one nanosecond off: t_k is k dt exactly, never accumulated
  const StampVerdict time = check_barrier_stamp(wrong_time, kRun, kDt, 3);
  EXPECT_EQ(time.kind(), StampVerdict::Kind::kNotStepTime);
  EXPECT_EQ(time.why(), "t_ns 3000001 is not step x dt");
}

TEST(common_protocol, RigStampMustBeNewerAndOfThisRun) {
  EXPECT_TRUE(check_rig_stamp(stamp(0), kRun, std::nullopt).ok());
  EXPECT_TRUE(check_rig_stamp(Stamp{kRun, 9, 123}, kRun, 8).ok());  // a rig's own t_ns
  EXPECT_EQ(check_rig_stamp(stamp(8), kRun, 8).why(), "step 8 is not newer than 8");
  EXPECT_EQ(check_rig_stamp(stamp(9, 1), kRun, 8).kind(), StampVerdict::Kind::kOtherRun);
}

TEST(common_protocol, LostStepMessageNamesTheWriterAndTheDepth) {
  EXPECT_EQ(lost_step_message("hil/plant/state", 1557, 1560, 256),
            "hil/plant/state step 1557 was lost: its writer is at step 1560 (more than 256 samples "
            "behind in real time: the writer's history dropped it)");
}

TEST(common_protocol, ModeFollowsTheFreeRunningRigs) {
  std::set<std::string> rigs;
  auto free_running = [&rigs](const std::string& n) { return rigs.count(n) != 0u; };
  EXPECT_EQ(step_mode(free_running, names::kController, names::kPlant, true), StepMode::kJoin);
  EXPECT_EQ(step_mode(free_running, names::kActuator, names::kController, false),
            StepMode::kOnInput);
  rigs = {names::kPlant};
  EXPECT_EQ(step_mode(free_running, names::kPlant, names::kActuator, false), StepMode::kOwnClock);
  EXPECT_EQ(step_mode(free_running, names::kController, names::kPlant, true), StepMode::kLatest);
  EXPECT_EQ(step_mode(free_running, names::kActuator, names::kController, false),
            StepMode::kOnInput);
  rigs = {names::kActuator};
  // The plant steps on ticks from the rig's latest delta, ahead of the controller.
  EXPECT_EQ(step_mode(free_running, names::kPlant, names::kActuator, false), StepMode::kLatest);
  EXPECT_EQ(step_mode(free_running, names::kController, names::kPlant, true),
            StepMode::kQueueAhead);
  EXPECT_STREQ(to_string(StepMode::kQueueAhead), "queue ahead");
}

TEST(common_protocol, OnInputRunsEachStepOnItsInputInOrder) {
  Harness h(StepMode::kOnInput);
  EXPECT_TRUE(h.offer(0, 10).ok());
  EXPECT_TRUE(h.offer(1, 11).ok());
  EXPECT_EQ(h.offer(3, 13).why(), "step 3, expected 2");  // a gap is never filled by a later step
  EXPECT_EQ(h.offer(1, 11).why(), "step 1, expected 2");  // nor a step run twice
  EXPECT_TRUE(h.offer(2, 12).ok());
  h.tick(50);  // ticks change nothing: the input is the grant
  const std::vector<Harness::Ran> expected{{0, 10, 0}, {1, 11, 0}, {2, 12, 0}};
  EXPECT_EQ(h.ran, expected);
  EXPECT_EQ(h.schedule.next(), 3u);
}

TEST(common_protocol, JoinWaitsForTheGrantAndTheInputInEitherOrder) {
  Harness h(StepMode::kJoin);
  h.offer(0, 10);
  EXPECT_TRUE(h.ran.empty());  // no grant yet
  h.tick(0);
  ASSERT_EQ(h.ran.size(), 1u);
  h.tick(3);  // the grant window: steps up to 3 granted, each still waits for its input
  EXPECT_EQ(h.ran.size(), 1u);
  h.offer(1, 11);
  h.offer(2, 12);
  h.offer(3, 13);
  EXPECT_EQ(h.ran.size(), 4u);
  h.offer(4, 14);  // beyond the grant: held
  EXPECT_EQ(h.ran.size(), 4u);
  h.tick(2);  // an older tick never takes the grant back, nor forward
  EXPECT_EQ(h.ran.size(), 4u);
  h.tick(4);
  ASSERT_EQ(h.ran.size(), 5u);
  EXPECT_EQ(h.ran.back(), (Harness::Ran{4, 14, 0}));
}

TEST(common_protocol, QueueAheadHoldsLaterInputsWithinItsDepth) {
  Harness h(StepMode::kQueueAhead);
  h.offer(2, 12);
  h.offer(1, 11);
  EXPECT_EQ(h.offer(1, 11).kind(), StampVerdict::Kind::kOutsideQueue);  // repeated
  EXPECT_EQ(h.offer(kStepQueueDepth, 0).why(), "step 64 outside [0, 64) or repeated");
  h.tick(5);
  EXPECT_TRUE(h.ran.empty());  // step 0 missing: nothing runs out of order
  h.offer(0, 10);
  const std::vector<Harness::Ran> expected{{0, 10, 0}, {1, 11, 0}, {2, 12, 0}};
  EXPECT_EQ(h.ran, expected);
  EXPECT_EQ(h.offer(1, 11).kind(), StampVerdict::Kind::kOutsideQueue);  // behind the next step
}

TEST(common_protocol, LatestRunsOnTicksFromTheNewestSampleAndCatchesUp) {
  Harness h(StepMode::kLatest, /*steps=*/6, /*first_latest=*/1);
  h.tick(0);
  h.tick(1);
  EXPECT_TRUE(h.ran.empty());                   // no sample yet
  EXPECT_TRUE(h.offer(17, 170, /*t=*/5).ok());  // a rig's own step number
  ASSERT_EQ(h.ran.size(), 1u);
  EXPECT_EQ(h.ran[0], (Harness::Ran{1, 170, 5}));
  EXPECT_EQ(h.offer(17, 171).why(), "step 17 is not newer than 17");
  h.offer(18, 180, 9);
  h.tick(4);  // behind the ticks: each missed step runs, in order, from the latest sample
  const std::vector<Harness::Ran> expected{{1, 170, 5}, {2, 180, 9}, {3, 180, 9}, {4, 180, 9}};
  EXPECT_EQ(h.ran, expected);
  h.tick(100);  // never beyond the run's steps
  EXPECT_EQ(h.ran.size(), 5u);
  EXPECT_EQ(h.ran.back().k, 5u);
}

TEST(common_protocol, OwnClockNeverStepsButKeepsTheLatest) {
  Harness h(StepMode::kOwnClock);
  EXPECT_FALSE(h.schedule.latest().has_value());
  h.offer(3, 30, 7);
  h.tick(10);
  EXPECT_TRUE(h.ran.empty());
  ASSERT_TRUE(h.schedule.latest().has_value());
  EXPECT_EQ(h.schedule.latest()->sample.value, 30u);
  EXPECT_EQ(h.schedule.latest()->arrival_ns, 7);
  h.schedule.hold_latest(Sample{99});  // the safe command held: value replaced, order kept
  EXPECT_EQ(h.schedule.latest()->sample.value, 99u);
  EXPECT_EQ(h.offer(3, 31).kind(), StampVerdict::Kind::kNotNewer);
  // Next to the barrier's producer, its stamps are the barrier's: any step, t_ns = step x dt.
  Harness barrier(StepMode::kOwnClock, 1000, 0, /*producer_barrier=*/true);
  EXPECT_TRUE(barrier.offer(3, 30).ok());
  EXPECT_TRUE(barrier.offer(2, 20).ok());
}

TEST(common_protocol, StopEndsEveryStep) {
  Harness h(StepMode::kOnInput);
  h.offer(0, 10);
  h.schedule.stop();
  h.offer(1, 11);
  EXPECT_EQ(h.ran.size(), 1u);
  EXPECT_TRUE(h.schedule.stopped());
}

TEST(common_protocol, AcksAreCumulativeInLockstepWithAWindow) {
  // W = 4: half window 2; with the grant at 10, steps below 8 need no ack.
  EXPECT_FALSE(ack_due(7, true, 4, false, 10));
  EXPECT_TRUE(ack_due(8, true, 4, false, 10));
  EXPECT_TRUE(ack_due(7, false, 4, false, 10));  // a failed step is always reported
  EXPECT_TRUE(ack_due(7, true, 4, true, 10));    // real time: every step
  EXPECT_TRUE(ack_due(0, true, 1, false, 10));   // W = 1: every step
}

TEST(common_protocol, PeriodClockSkipsMissedDeadlines) {
  const PeriodClock clock{1000, 100};
  EXPECT_EQ(clock.deadline(3), 1300);
  const PeriodClock::Next on_time = clock.after(3, 1350);
  EXPECT_EQ(on_time.n, 4u);
  EXPECT_EQ(on_time.missed, 0u);
  const PeriodClock::Next late = clock.after(3, 1620);  // period 3 ended after deadlines 4, 5, 6
  EXPECT_EQ(late.n, 7u);
  EXPECT_EQ(late.missed, 3u);
}

TEST(common_protocol, ClockIsLostOnlyInARunAndBeyondTheLimit) {
  constexpr std::int64_t kLimit = 500'000'000;
  EXPECT_EQ(clock_lost(1, 1 + kLimit, kLimit, true), "");
  EXPECT_EQ(clock_lost(1, 2 + kLimit, kLimit, true), "lost the clock: no heartbeat for 500 ms");
  EXPECT_EQ(clock_lost(1, 10 * kLimit, kLimit, false), "");  // no run: nothing to lose
  EXPECT_EQ(clock_lost(0, 10 * kLimit, kLimit, true), "");   // never seen
}

TEST(common_protocol, LatestInputWatchdogCountsStaleUsesAndSilence) {
  LatestInputWatchdog w;
  EXPECT_FALSE(w.armed());
  EXPECT_EQ(w.silence(1'000'000'000, true), "");
  w.arm("hil/plant/state", "plant", 5 * kDt, 500'000'000);
  EXPECT_FALSE(w.used(0, 5 * kDt).stale);  // at the limit: not stale
  std::vector<std::uint64_t> logged;
  for (int i = 0; i < 10; ++i) {
    const LatestInputWatchdog::Use use = w.used(0, 6 * kDt);
    EXPECT_TRUE(use.stale);
    EXPECT_EQ(use.publish_now, i == 0);
    if (use.log) logged.push_back(use.stale_count);
  }
  EXPECT_EQ(logged, (std::vector<std::uint64_t>{1, 2, 3, 4, 8}));
  EXPECT_EQ(w.stale_inputs(), 10u);
  EXPECT_EQ(w.stale_message(w.used(0, 6 * kDt)),
            "stale input: hil/plant/state from plant was 6000 us old at use (limit 5000 us); 11 "
            "stale step(s)");
  // Silence counts from tick 0 (or the resume) or the latest arrival, whichever is later.
  w.watch_from(1'000'000'000);
  EXPECT_EQ(w.silence(1'400'000'000, true), "");
  EXPECT_EQ(w.silence(1'600'000'000, false), "");  // paused: not judged
  EXPECT_EQ(w.silence(1'600'000'000, true),
            "no new hil/plant/state sample from the plant for 600 ms (watchdog.rig_silence_s 0.5 "
            "s): the plant stopped or died");
  w.arrived(1'550'000'000);
  EXPECT_EQ(w.silence(1'600'000'000, true), "");
}

}  // namespace
