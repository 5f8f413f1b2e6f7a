// The live control metrics (monitor/include/hil/monitor/loop_metrics.hpp) on signals whose answer
// is known in closed form.
#include "hil/monitor/loop_metrics.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace {

using hil::monitor::LoopMetrics;
using hil::monitor::LoopMetricsOptions;
using hil::monitor::LoopSample;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;

LoopSample at(std::uint64_t k) {
  LoopSample s;
  s.step = k;
  s.t_s = static_cast<double>(k) * kDt;
  return s;
}

TEST(LoopMetrics, RmsAndMaxOfTheTrackingErrorOverTheWindow) {
  LoopMetrics metrics;  // 2 s window
  // e alternates +a, -a: rms a, max a. Then a larger error long ago must have left the window.
  for (std::uint64_t k = 0; k < 1000; ++k) {
    LoopSample s = at(k);
    s.gamma_rad = 0.5;  // e = 0.5, leaves the window later
    metrics.add(s);
  }
  for (std::uint64_t k = 1000; k < 4000; ++k) {
    LoopSample s = at(k);
    s.gamma_d_rad = 0.1;
    s.gamma_rad = 0.1 + (k % 2 == 0 ? 0.02 : -0.02);
    metrics.add(s);
  }
  const auto m = metrics.snapshot();
  EXPECT_EQ(m.steps, 2000u);  // t in (4.0 - 2.0, 3.999]
  EXPECT_EQ(m.last_step, 3999u);
  EXPECT_NEAR(m.span_s, 1.999, 1e-9);
  EXPECT_EQ(m.missing, 0u);
  EXPECT_NEAR(m.rms_error_rad, 0.02, 1e-12);
  EXPECT_NEAR(m.max_abs_error_rad, 0.02, 1e-12);
}

TEST(LoopMetrics, FractionsFromTheActuatorStatusBits) {
  LoopMetrics metrics;
  for (std::uint64_t k = 0; k < 1000; ++k) {
    LoopSample s = at(k);
    if (k % 4 == 0) s.actuator_status |= 1u;   // dead band: 1/4
    if (k % 5 == 0) s.actuator_status |= 2u;   // backlash holding: 1/5
    if (k % 10 == 0) s.actuator_status |= 4u;  // saturated: 1/10
    if (k % 20 == 0) s.actuator_status |= 8u;  // rate limited: 1/20
    if (k % 2 == 0) s.guard_flags |= 2u;       // u clipped by the guard: 1/2
    metrics.add(s);
  }
  const auto m = metrics.snapshot();
  EXPECT_DOUBLE_EQ(m.dead_band_fraction, 0.25);
  EXPECT_DOUBLE_EQ(m.backlash_hold_fraction, 0.2);
  EXPECT_DOUBLE_EQ(m.saturated_fraction, 0.1);
  EXPECT_DOUBLE_EQ(m.rate_limited_fraction, 0.05);
  EXPECT_DOUBLE_EQ(m.u_limited_fraction, 0.5);
}

TEST(LoopMetrics, GapsAreCountedAndOldOrRepeatedStepsIgnored) {
  LoopMetrics metrics;
  EXPECT_TRUE(metrics.add(at(10)));
  EXPECT_TRUE(metrics.add(at(11)));
  EXPECT_TRUE(metrics.add(at(15)));  // 12, 13, 14 lost by the monitor
  EXPECT_FALSE(metrics.add(at(15)));
  EXPECT_FALSE(metrics.add(at(12)));
  const auto m = metrics.snapshot();
  EXPECT_EQ(m.steps, 3u);
  EXPECT_EQ(m.missing, 3u);
  metrics.reset();
  EXPECT_EQ(metrics.snapshot().steps, 0u);
  EXPECT_TRUE(metrics.add(at(3)));  // after a reset (a new run) steps start over
}

TEST(LoopMetrics, DetectsASustainedOscillationOfDelta) {
  LoopMetrics metrics;
  const double amplitude = 0.02, period = 0.25;  // 1.15 deg, 4 Hz
  for (std::uint64_t k = 0; k < 3000; ++k) {
    LoopSample s = at(k);
    s.delta_rad = 0.05 + amplitude * std::sin(2 * kPi * s.t_s / period);
    metrics.add(s);
  }
  const auto cycle = metrics.snapshot().limit_cycle;
  EXPECT_TRUE(cycle.detected);
  EXPECT_GE(cycle.reversals, 15u);  // 2 s of a 4 Hz sine: 16 extremes
  EXPECT_NEAR(cycle.period_s, period, 2e-3);
  EXPECT_NEAR(cycle.amplitude_rad, amplitude, 1e-4);
  EXPECT_LT(cycle.half_period_cv, 0.02);
}

TEST(LoopMetrics, ASquareWaveOfADeadBandLoopIsACycleToo) {
  // The dead-band limit cycle looks like this: delta jumps between two levels and holds.
  LoopMetrics metrics;
  for (std::uint64_t k = 0; k < 2500; ++k) {
    LoopSample s = at(k);
    s.delta_rad = (k / 100) % 2 == 0 ? 0.03 : -0.01;  // period 0.2 s, swing 0.04 rad
    metrics.add(s);
  }
  const auto cycle = metrics.snapshot().limit_cycle;
  EXPECT_TRUE(cycle.detected);
  EXPECT_NEAR(cycle.period_s, 0.2, 1e-9);
  EXPECT_NEAR(cycle.amplitude_rad, 0.02, 1e-12);
}

TEST(LoopMetrics, NoCycleForAConvergingResponseARampOrNoise) {
  {
    // A decaying oscillation that settles: few reversals above the resolution... still regular,
    // but its amplitude over the window's later part is below the threshold once it has settled.
    LoopMetrics metrics;
    for (std::uint64_t k = 0; k < 6000; ++k) {
      LoopSample s = at(k);
      s.delta_rad = 0.05 * std::exp(-3.0 * s.t_s) * std::cos(2 * kPi * 2.0 * s.t_s);
      metrics.add(s);
    }
    EXPECT_FALSE(metrics.snapshot().limit_cycle.detected);
  }
  {
    LoopMetrics metrics;
    for (std::uint64_t k = 0; k < 3000; ++k) {
      LoopSample s = at(k);
      s.delta_rad = 1e-4 * static_cast<double>(k);
      metrics.add(s);
    }
    const auto cycle = metrics.snapshot().limit_cycle;
    EXPECT_FALSE(cycle.detected);
    EXPECT_EQ(cycle.reversals, 0u);
  }
  {
    // White noise far above the resolution: many reversals, but irregular half-periods.
    LoopMetrics metrics;
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.01);
    for (std::uint64_t k = 0; k < 3000; ++k) {
      LoopSample s = at(k);
      s.delta_rad = noise(rng);
      metrics.add(s);
    }
    const auto cycle = metrics.snapshot().limit_cycle;
    EXPECT_GT(cycle.reversals, 100u);
    EXPECT_GT(cycle.half_period_cv, 0.25);
    EXPECT_FALSE(cycle.detected);
  }
}

TEST(LoopMetrics, RefusesOptionsOutOfRange) {
  LoopMetricsOptions bad;
  bad.window_s = 0;
  EXPECT_THROW(LoopMetrics{bad}, std::invalid_argument);
  bad = {};
  bad.min_reversals = 1;
  EXPECT_THROW(LoopMetrics{bad}, std::invalid_argument);
  bad = {};
  bad.min_amplitude_rad = -1;
  EXPECT_THROW(LoopMetrics{bad}, std::invalid_argument);
}

TEST(LoopMetrics, TextAndJson) {
  LoopMetrics metrics;
  EXPECT_EQ(hil::monitor::format(metrics.snapshot()), "metrics: no step yet");
  for (std::uint64_t k = 0; k < 100; ++k) {
    LoopSample s = at(k);
    s.gamma_rad = 0.01;
    metrics.add(s);
  }
  const std::string text = hil::monitor::format(metrics.snapshot());
  EXPECT_NE(text.find("rms e 0.573 deg"), std::string::npos) << text;
  const std::string json = hil::monitor::to_json_text(metrics.snapshot());
  EXPECT_NE(json.find("\"steps\":100"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rms_error_rad\":0.01"), std::string::npos) << json;
  EXPECT_NE(json.find("\"detected\":false"), std::string::npos) << json;
}

}  // namespace
