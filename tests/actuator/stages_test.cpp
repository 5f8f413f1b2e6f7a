#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

#include "hil/actuator/stages.hpp"

namespace hil::actuator {
namespace {

constexpr double kDt = 1e-3;  // the testbench's control step, s

// ---- Dead zone, eq (3) / (48) ----------------------------------------------------------------

TEST(actuator_dead_zone, Equation48ExactlyAsPrinted) {
  DeadZone dz(DeadZoneParams{});  // the defaults are Example 9
  for (double u : {-2.0, -1.0, -0.5, -0.35, -0.3, 0.0, 0.1, 0.35, 0.3500001, 0.6, 1.5}) {
    const double expected = u >= 0.35 ? 1.2 * (u - 0.35) : u <= -0.35 ? 1.2 * (u + 0.35) : 0.0;
    EXPECT_EQ(dz.step(u, 0.0, kDt), expected) << "u = " << u;
  }
}

TEST(actuator_dead_zone, ZeroInsideAndAtTheBreakpointsFlagStrictlyInside) {
  DeadZone dz(DeadZoneParams{});
  for (double u : {-0.3499999, -0.2, 0.0, 0.2, 0.3499999}) {
    EXPECT_EQ(dz.step(u, 0.0, kDt), 0.0) << u;
    EXPECT_EQ(dz.status(), kInDeadBand) << u;
  }
  EXPECT_EQ(dz.step(0.35, 0.0, kDt), 0.0);  // 1.2 (b_r - b_r)
  EXPECT_EQ(dz.status(), 0u);               // on the branch u >= b_r of eq (3), not inside
  EXPECT_EQ(dz.step(-0.35, 0.0, kDt), 0.0);
  EXPECT_EQ(dz.status(), 0u);
  EXPECT_GT(dz.step(std::nextafter(0.35, 1.0), 0.0, kDt), 0.0);
  EXPECT_LT(dz.step(std::nextafter(-0.35, -1.0), 0.0, kDt), 0.0);
  dz.step(0.1, 0.0, kDt);
  dz.reset();
  EXPECT_EQ(dz.status(), 0u);
}

TEST(actuator_dead_zone, AsymmetricSlopesAndBreakpoints) {
  const DeadZoneParams p{2.0, 0.5, 0.1, 0.3};  // k_r, k_l, b_r, b_l
  DeadZone dz(p);
  EXPECT_EQ(dz.step(0.09, 0, kDt), 0.0);
  EXPECT_EQ(dz.step(-0.29, 0, kDt), 0.0);
  EXPECT_NEAR(dz.step(0.6, 0, kDt), 2.0 * 0.5, 1e-15);
  EXPECT_NEAR(dz.step(-0.8, 0, kDt), 0.5 * -0.5, 1e-15);
  // Slope outside the band by finite differences.
  const double h = 1e-3;
  EXPECT_NEAR((dz.step(0.5 + h, 0, kDt) - dz.step(0.5, 0, kDt)) / h, 2.0, 1e-9);
  EXPECT_NEAR((dz.step(-0.5, 0, kDt) - dz.step(-0.5 - h, 0, kDt)) / h, 0.5, 1e-9);
}

TEST(actuator_dead_zone, ModellingErrorEq4StaysWithinBound) {
  for (const DeadZoneParams& p : {DeadZoneParams{}, DeadZoneParams{2.0, 0.5, 0.1, 0.3}}) {
    DeadZone dz(p);
    const double bound = dead_zone_error_bound(p);
    double worst = 0.0;
    for (int i = -40000; i <= 40000; ++i) {
      const double u = i * 5e-5;  // sweep [-2, 2] rad through both breakpoints
      const double eps = dead_zone_modelling_error(p, u);
      const double k = u >= 0.0 ? p.slope_right : p.slope_left;
      EXPECT_NEAR(eps, dz.step(u, 0, kDt) - k * u, 1e-15) << u;  // eps = delta - k u, eq (2)
      worst = std::max(worst, std::abs(eps));
    }
    EXPECT_LE(worst, bound);
    // The sup of |eps| is max(k_r b_r, k_l b_l), reached for |u| beyond the breakpoints. The
    // paper's k_max max(b_r, b_l) equals it for a symmetric dead zone and is conservative otherwise
    // (0.6 vs 0.2 rad for the asymmetric case here).
    EXPECT_DOUBLE_EQ(worst,
                     std::max(p.slope_right * p.break_right_rad, p.slope_left * p.break_left_rad));
    std::printf(
        "[eq (4) dead zone k=(%.2f, %.2f) b=(%.3f, %.3f)] max |eps| seen = %.6f rad, "
        "bound k_max max(b_r, b_l) = %.6f rad\n",
        p.slope_right, p.slope_left, p.break_right_rad, p.break_left_rad, worst, bound);
    RecordProperty("dead_zone_max_eps_rad", std::to_string(worst));
    RecordProperty("dead_zone_eps_bound_rad", std::to_string(bound));
  }
  EXPECT_NEAR(dead_zone_error_bound(DeadZoneParams{}), 1.2 * 0.35, 1e-15);
}

// ---- Backlash, eq (5) / (49) -----------------------------------------------------------------

TEST(actuator_backlash, Equation49RampUpReverseAndHold) {
  const BacklashParams p;  // Example 10: k = 1.2, B_r = 1/57.3, B_l = -1/57.3
  EXPECT_EQ(p.slope, 1.2);
  EXPECT_EQ(p.right_rad, 1.0 / 57.3);
  EXPECT_EQ(p.left_rad, -1.0 / 57.3);
  Backlash b(p);
  const double k = 1.2, br = 1.0 / 57.3, bl = -1.0 / 57.3;

  // Increasing from 0: held at 0 until u passes B_r, then delta = k (u - B_r).
  double u = 0.0;
  for (int i = 1; i <= 200; ++i) {
    u = i * 1e-3;
    const double d = b.step(u, i * kDt, kDt);
    if (u <= br) {
      EXPECT_EQ(d, 0.0) << u;
      EXPECT_EQ(b.status(), u < br ? kBacklashHolding : 0u) << u;
    } else {
      EXPECT_EQ(d, k * (u - br)) << u;
      EXPECT_EQ(b.status(), 0u) << u;
    }
  }
  const double top = b.output();
  EXPECT_NEAR(top, k * (0.2 - br), 1e-15);

  // Reversal: held at `top` while the play B_r - B_l is crossed, then delta = k (u - B_l).
  const double release_u = 0.2 - (br - bl);  // where k (u - B_l) comes down to `top`
  int held = 0;
  for (int i = 1; i <= 200; ++i) {
    u = 0.2 - i * 1e-3;
    const double d = b.step(u, 0.2 + i * kDt, kDt);
    if (u > release_u + 1e-12) {
      EXPECT_EQ(d, top) << u;
      EXPECT_EQ(b.status(), kBacklashHolding) << u;
      ++held;
    } else if (u < release_u - 1e-12) {
      EXPECT_EQ(d, k * (u - bl)) << u;
      EXPECT_EQ(b.status(), 0u) << u;
    }
    // The output never leaves the band between the two lines.
    EXPECT_GE(d, k * (u - br) - 1e-15);
    EXPECT_LE(d, k * (u - bl) + 1e-15);
  }
  EXPECT_EQ(held, 34);  // (B_r - B_l) / 1e-3 = 34.9 steps of 1 mrad each

  // At rest on a line: in contact, output unchanged, not flagged as holding.
  const double rest = b.output();
  EXPECT_EQ(b.step(u, 1.0, kDt), rest);
  EXPECT_EQ(b.status(), 0u);

  b.reset();
  EXPECT_EQ(b.output(), 0.0);
  EXPECT_EQ(b.status(), 0u);
}

TEST(actuator_backlash, InitialOutputOutsideTheBandSnapsToTheNearestLine) {
  BacklashParams p;
  p.initial_output_rad = 0.5;
  Backlash b(p);
  EXPECT_NEAR(b.step(0.0, 0, kDt), 1.2 / 57.3, 1e-15);  // k (0 - B_l)
}

TEST(actuator_backlash, ModellingErrorEq6StaysWithinBound) {
  const BacklashParams p;
  Backlash b(p);
  const double bound = backlash_error_bound(p);
  double worst = 0.0;
  // A command that reverses at many amplitudes and rates: 0.3 sin(t) + 0.05 sin(7.3 t), 60 s.
  for (int i = 0; i < 60000; ++i) {
    const double t = i * kDt;
    const double u = 0.3 * std::sin(t) + 0.05 * std::sin(7.3 * t);
    const double d = b.step(u, t, kDt);
    EXPECT_NEAR(b.modelling_error(), d - p.slope * u, 1e-15);
    worst = std::max(worst, std::abs(b.modelling_error()));
  }
  EXPECT_LE(worst, bound + 1e-15);
  EXPECT_GT(worst, 0.99 * bound);
  std::printf(
      "[eq (6) backlash k=1.2 B=+-1/57.3] max |eps| seen = %.6f rad, bound k max(|B_r|, "
      "|B_l|) = %.6f rad\n",
      worst, bound);
  RecordProperty("backlash_max_eps_rad", std::to_string(worst));
  RecordProperty("backlash_eps_bound_rad", std::to_string(bound));
}

// ---- General form, eq (2) --------------------------------------------------------------------

TEST(actuator_general_form, DefaultIsIdentity) {
  GeneralForm g(GeneralFormParams{});
  for (double u : {-1.0, 0.0, 0.25}) EXPECT_EQ(g.step(u, 3.0, kDt), u);
  EXPECT_EQ(g.status(), 0u);
}

TEST(actuator_general_form, SlopeBoundsAndBoundedOffset) {
  GeneralFormParams p;
  p.slope_mean = 1.1;
  p.slope_amplitude = -0.3;
  p.slope_frequency_radps = 2.0;
  p.offset_amplitude_rad = 0.02;
  p.offset_width_rad = 0.05;
  GeneralForm g(p);
  EXPECT_DOUBLE_EQ(g.slope_min(), 0.8);
  EXPECT_DOUBLE_EQ(g.slope_max(), 1.4);
  for (int i = 0; i < 20000; ++i) {
    const double t = i * kDt;
    const double k = g.slope(t);
    EXPECT_GE(k, g.slope_min());
    EXPECT_LE(k, g.slope_max());
    EXPECT_GT(k, 0.0);  // Assumption 2
    const double u = 0.5 * std::sin(0.7 * t);
    const double eps = g.step(u, t, kDt) - k * u;
    EXPECT_LE(std::abs(eps), 0.02);
    EXPECT_NEAR(eps, 0.02 * std::tanh(u / 0.05), 1e-15);
  }
  EXPECT_NEAR(g.slope(std::acos(-1.0) / 4), 1.1 - 0.3, 1e-15);  // sin(pi/2) = 1
}

// ---- Saturation ------------------------------------------------------------------------------

TEST(actuator_saturation, LimitsAndFlag) {
  Saturation s(SaturationParams{});
  const double limit = 25.0 * std::acos(-1.0) / 180.0;
  EXPECT_NEAR(s.params().max_rad, limit, 1e-15);
  EXPECT_EQ(s.step(0.1, 0, kDt), 0.1);
  EXPECT_EQ(s.status(), 0u);
  EXPECT_EQ(s.step(1.0, 0, kDt), s.params().max_rad);
  EXPECT_EQ(s.status(), kSaturated);
  EXPECT_EQ(s.step(-1.0, 0, kDt), s.params().min_rad);
  EXPECT_EQ(s.status(), kSaturated);
  EXPECT_EQ(s.step(s.params().max_rad, 0, kDt), s.params().max_rad);
  EXPECT_EQ(s.status(), 0u);  // at the limit, not beyond it

  Saturation asym(SaturationParams{-0.1, 0.3});
  EXPECT_EQ(asym.step(-0.2, 0, kDt), -0.1);
  EXPECT_EQ(asym.step(0.2, 0, kDt), 0.2);
}

// ---- Rate limit ------------------------------------------------------------------------------

TEST(actuator_rate_limit, RespectedExactlyAndFlagged) {
  for (double dt : {1e-3, 7e-4, 0.0123}) {
    RateLimit r(RateLimitParams{});
    const double rate = r.params().max_rate_radps;
    double previous = r.output();
    int limited = 0;
    for (int i = 0; i < 5000; ++i) {
      // Large, irregular jumps (a bang-bang command with a drifting level).
      const double u = ((i / 37) % 2 == 0 ? 1.0 : -1.0) * (0.3 + 0.1234567 * std::sin(0.01 * i));
      const double d = r.step(u, i * dt, dt);
      EXPECT_LE(std::abs(d - previous), rate * dt) << "i = " << i << " dt = " << dt;
      if (r.status() == kRateLimited) {
        ++limited;
      } else {
        EXPECT_EQ(d, u);  // within reach: output = input
      }
      previous = d;
    }
    EXPECT_GT(limited, 0);
  }
}

TEST(actuator_rate_limit, RampsAtTheRateThenSettles) {
  RateLimitParams p;
  p.max_rate_radps = 1.0;
  RateLimit r(p);
  double d = 0;
  for (int i = 1; i <= 100; ++i) d = r.step(0.2, i * kDt, kDt);
  EXPECT_NEAR(d, 0.1, 1e-12);  // 100 steps of 1 mrad
  EXPECT_EQ(r.status(), kRateLimited);
  for (int i = 101; i <= 300; ++i) d = r.step(0.2, i * kDt, kDt);
  EXPECT_EQ(d, 0.2);
  EXPECT_EQ(r.status(), 0u);
  EXPECT_EQ(r.step(0.5, 0, 0.0), 0.2);  // dt = 0: cannot move
  EXPECT_THROW(r.step(0.5, 0, -1e-3), std::invalid_argument);
  r.reset();
  EXPECT_EQ(r.output(), 0.0);
}

// ---- First-order lag -------------------------------------------------------------------------

TEST(actuator_lag, StepResponseMatchesExponential) {
  FirstOrderLag lag(LagParams{});
  const double tau = 0.05;
  double worst = 0.0;
  for (int i = 1; i <= 500; ++i) {
    const double y = lag.step(1.0, i * kDt, kDt);
    worst = std::max(worst, std::abs(y - (1.0 - std::exp(-i * kDt / tau))));
  }
  EXPECT_LT(worst, 1e-13);  // exact ZOH discretisation: only roundoff remains
  // A coarse step is exact too (no discretisation error for a held input).
  FirstOrderLag coarse(LagParams{0.05, 0.0});
  EXPECT_NEAR(coarse.step(2.0, 0, 0.1), 2.0 * (1.0 - std::exp(-2.0)), 1e-15);
  coarse.reset();
  EXPECT_EQ(coarse.output(), 0.0);
}

// ---- Invalid parameters ----------------------------------------------------------------------

void expect_invalid(const std::function<void()>& construct, const std::string& field) {
  try {
    construct();
    ADD_FAILURE() << "expected std::invalid_argument naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos)
        << "message '" << e.what() << "' does not name " << field;
  }
}

TEST(actuator_params, InvalidParamsThrowNamingTheField) {
  expect_invalid([] { DeadZone(DeadZoneParams{0.0, 1.2, 0.35, 0.35}); }, "slope_right");
  expect_invalid([] { DeadZone(DeadZoneParams{1.2, -1.0, 0.35, 0.35}); }, "slope_left");
  expect_invalid([] { DeadZone(DeadZoneParams{1.2, 1.2, -0.1, 0.35}); }, "break_right_rad");
  expect_invalid([] { DeadZone(DeadZoneParams{1.2, 1.2, 0.35, 0.0}); }, "break_left_rad");
  expect_invalid([] { Backlash(BacklashParams{0.0, 0.01, -0.01, 0}); }, "slope");
  expect_invalid([] { Backlash(BacklashParams{1.2, -0.01, -0.01, 0}); }, "right_rad");
  expect_invalid([] { Backlash(BacklashParams{1.2, 0.01, 0.01, 0}); }, "left_rad");
  expect_invalid(
      [] {
        Backlash(BacklashParams{1.2, 0.01, -0.01, std::nan("")});
      },
      "initial_output_rad");
  expect_invalid([] { GeneralForm(GeneralFormParams{1.0, 1.0, 1.0, 0.0, 0.1}); }, "slope_mean");
  expect_invalid(
      [] {
        GeneralForm(GeneralFormParams{1.0, 0.0, 0.0, 0.0, 0.0});
      },
      "offset_width_rad");
  expect_invalid([] { Saturation(SaturationParams{0.2, 0.1}); }, "max_rad");
  expect_invalid([] { RateLimit(RateLimitParams{0.0, 0.0}); }, "max_rate_radps");
  expect_invalid([] { FirstOrderLag(LagParams{0.0, 0.0}); }, "time_constant_s");
}

}  // namespace
}  // namespace hil::actuator
