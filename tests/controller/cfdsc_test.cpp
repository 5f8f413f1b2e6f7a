// Unit tests of the saturation-aware law "cfdsc" (controller/include/hil/controller/cfdsc.hpp):
// parameter checks, that it is scheme 1 bit for bit while no limit acts (xi stays exactly zero),
// the command filter and compensation when a limit acts (xi driven by v - v0, zeta held), the
// actuator inverses, guarded commands on bad input, determinism and a closed-loop sanity run.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "closed_loop_sim.hpp"
#include "hil/controller/cfdsc.hpp"
#include "hil/controller/dsc.hpp"
#include "hil/controller/factory.hpp"
#include "hil/controller/nussbaum.hpp"

namespace hil::controller {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

bool bit_equal(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Limits far beyond anything the law asks for: the command filter never acts.
CfdscParams unlimited() {
  CfdscParams p;
  p.delta_min_rad = -100.0;
  p.delta_max_rad = 100.0;
  p.delta_rate_max_radps = 1e9;
  p.delta_trim_rad = 0.0;
  p.inverse = ActuatorInverse::kNone;
  p.dsc.guard.command_limit_rad = 1e6;
  // The paper's (15), (19), (23): no model terms, no cross terms, no lead (the defaults of
  // q_command_limit, zeta_gain and the zeta projection do not act).
  p.use_nominal_model = false;
  p.cross_terms = false;
  p.lag_time_constant_s = 0.0;
  return p;
}

Measurement measurement_at(const testing::PlantState& x, double t) {
  Measurement m;
  m.t_s = t;
  m.gamma_rad = x[0];
  m.theta_rad = x[1];
  m.q_radps = x[2];
  m.reference = reference_at(ReferenceParams{}, t);
  return m;
}

TEST(controller_cfdsc, RejectsBadParameters) {
  auto throws = [](auto mutate) {
    CfdscParams p;
    mutate(p);
    EXPECT_THROW(CommandFilteredDscNussbaum c(p), std::invalid_argument);
  };
  throws([](CfdscParams& p) { p.dsc.k1 = -1.0; });  // the DscParams checks apply
  throws([](CfdscParams& p) { p.dsc.tau3 = 0.0; });
  throws([](CfdscParams& p) { p.delta_min_rad = p.delta_max_rad; });
  throws([](CfdscParams& p) { p.delta_max_rad = std::numeric_limits<double>::infinity(); });
  throws([](CfdscParams& p) { p.delta_rate_max_radps = 0.0; });
  throws([](CfdscParams& p) { p.delta_rate_max_radps = std::nan(""); });
  throws([](CfdscParams& p) { p.delta_trim_rad = std::nan(""); });
  throws([](CfdscParams& p) { p.dsc.f3_nominal_per_s2 = std::nan(""); });
  throws([](CfdscParams& p) { p.dead_zone_slope_left = 0.0; });
  throws([](CfdscParams& p) { p.dead_zone_break_right_rad = -0.1; });
  throws([](CfdscParams& p) { p.backlash_slope = -1.2; });
  throws([](CfdscParams& p) { p.backlash_left_rad = 0.01; });
  throws([](CfdscParams& p) { p.backlash_right_rad = -0.01; });
  throws([](CfdscParams& p) { p.dsc.guard.command_limit_rad = 0.0; });
  throws([](CfdscParams& p) { p.f2_nominal_per_s2 = std::nan(""); });
  throws([](CfdscParams& p) { p.lag_time_constant_s = -0.01; });
  throws([](CfdscParams& p) { p.lead_time_constant_s = 0.0; });
  throws([](CfdscParams& p) { p.q_command_limit_radps = 0.0; });
  throws([](CfdscParams& p) { p.zeta_gain = -1.0; });
  throws([](CfdscParams& p) { p.zeta_min = 2.0; });  // zeta0 = 1 below it
  throws([](CfdscParams& p) {
    p.zeta_min = 1.5;
    p.zeta_max = 1.2;
  });
  EXPECT_NO_THROW(CommandFilteredDscNussbaum c(CfdscParams{}));
}

TEST(controller_cfdsc, FactoryBuildsItAndNamesIt) {
  const auto c = make_controller("cfdsc", DscParams{}, PidParams{}, CfdscParams{});
  ASSERT_NE(c, nullptr);
  EXPECT_STREQ(c->name(), "cfdsc");
  CfdscParams bad;
  bad.delta_rate_max_radps = -1.0;
  EXPECT_THROW(make_controller("cfdsc", DscParams{}, PidParams{}, bad), std::invalid_argument);
  // The three-argument form gives cfdsc the DscParams it is handed.
  DscParams dsc;
  dsc.k1 = -1.0;
  EXPECT_THROW(make_controller("cfdsc", dsc, PidParams{}), std::invalid_argument);
}

// While no limit acts, v == v0 exactly, so b3 (v - v0) = 0, xi stays exactly 0, ebar_i = e_i and
// the law is scheme 1: the same commands and states, bit for bit, over a closed-loop run.
TEST(controller_cfdsc, WithoutActiveLimitsItIsSchemeOneBitForBit) {
  const CfdscParams cp = unlimited();
  CommandFilteredDscNussbaum cf(cp);
  AdaptiveDscNussbaum s1(cp.dsc);
  testing::SimSetup setup;  // Section 5: dead zone (48), disturbances
  testing::PlantState x{0.0, 0.0, 0.0};
  const double dt = 1e-3;
  for (int k = 0; k < 5000; ++k) {
    const Measurement m = measurement_at(x, k * dt);
    const double u1 = s1.step(m, dt);
    const double uc = cf.step(m, dt);
    ASSERT_TRUE(bit_equal(u1, uc)) << "step " << k << ": " << u1 << " vs " << uc;
    ASSERT_FALSE(cf.limited()) << "step " << k;
    ASSERT_EQ(cf.state().xi1_rad, 0.0);
    ASSERT_EQ(cf.state().xi2_rad, 0.0);
    ASSERT_EQ(cf.state().xi3_radps, 0.0);
    ASSERT_TRUE(bit_equal(s1.state().zeta, cf.state().dsc.zeta)) << "step " << k;
    ASSERT_TRUE(bit_equal(s1.state().delta_hat3, cf.state().dsc.delta_hat3)) << "step " << k;
    ASSERT_TRUE(bit_equal(s1.diagnostics().w3_norm, cf.diagnostics().w3_norm)) << "step " << k;
    ASSERT_TRUE(bit_equal(s1.diagnostics().e3_radps, cf.diagnostics().e3_radps)) << "step " << k;
    const testing::PlantState dx = testing::plant_derivative(
        setup.plant, x, testing::dead_zone_48(u1), m.t_s, setup.disturbance);
    for (int i = 0; i < 3; ++i) x[i] += dt * dx[i];
  }
  // The run did move zeta and the weights: the comparison was not of two idle laws.
  EXPECT_NE(cf.state().dsc.zeta, cp.dsc.zeta0);
  EXPECT_GT(cf.state().dsc.w3.norm(), 0.0);
}

// A measurement far from the reference makes |v0| large; with a 2 deg stop the demand is clipped,
// xi_3 moves by dt b3 (v - v0) on the first step (then xi_2, xi_1 follow through their filters),
// zeta is held, and the adaptation sees ebar_i = e_i - xi_i.
TEST(controller_cfdsc, MagnitudeLimitDrivesXiAndHoldsZeta) {
  CfdscParams p = unlimited();
  p.delta_min_rad = -2.0 * kDeg;
  p.delta_max_rad = 2.0 * kDeg;
  p.dsc.zeta0 = 1.5;  // N(1.5) = -6.7: a large demand
  CommandFilteredDscNussbaum c(p);
  Measurement m;
  m.gamma_rad = -0.05;  // 2.9 deg below the reference (gamma_d = 0 at t = 0)
  m.reference = reference_at(ReferenceParams{}, 0.0);
  const double dt = 1e-3;
  const double u = c.step(m, dt);
  const double v0 = c.demand_unlimited_rad();
  ASSERT_TRUE(c.limited());
  ASSERT_GT(std::abs(v0), 2.0 * kDeg);
  const double v = v0 > 0.0 ? 2.0 * kDeg : -2.0 * kDeg;
  // The rate filter starts at zero, so the first demand is also rate limited at 1e9 rad/s: no.
  EXPECT_EQ(c.demand_limited_rad(), v);
  EXPECT_EQ(u, v);                     // no inverse
  EXPECT_EQ(c.state().dsc.zeta, 1.5);  // held while limited
  EXPECT_NEAR(c.state().xi3_radps, dt * p.dsc.f3_nominal_per_s2 * (v - v0), 1e-15);
  EXPECT_EQ(c.state().xi2_rad, 0.0);  // xi_2 sees xi_3 of the previous step (0) first
  EXPECT_EQ(c.state().xi1_rad, 0.0);
  const double xi3 = c.state().xi3_radps;
  c.step(m, dt);
  EXPECT_NEAR(c.state().xi2_rad, dt * xi3, 1e-18);
  c.step(m, dt);
  EXPECT_NE(c.state().xi1_rad, 0.0);
  EXPECT_EQ(c.state().dsc.zeta, 1.5);

  // Without the freeze, zeta integrates ebar3 s on the same limited step.
  p.freeze_zeta_while_limited = false;
  CommandFilteredDscNussbaum free_zeta(p);
  free_zeta.step(m, dt);
  EXPECT_TRUE(free_zeta.limited());
  EXPECT_NE(free_zeta.state().dsc.zeta, 1.5);
}

// Once the limit stops acting, xi decays through its stable filters (-k_i xi_i): on the
// reference with gamma_d = 0 the demand is 0, so xi follows the Euler recurrence exactly.
TEST(controller_cfdsc, XiDecaysOnceTheLimitStopsActing) {
  CfdscParams p = unlimited();
  CommandFilteredDscNussbaum c(p);
  CfdscState st = c.state();
  st.xi1_rad = 0.01;
  st.xi2_rad = 0.02;
  st.xi3_radps = 0.03;
  c.set_state(st);
  ReferenceParams zero;
  zero.amplitude_rad = 0.0;
  Measurement m;
  m.reference = reference_at(zero, 0.0);
  const double dt = 1e-3;
  double xi1 = 0.01, xi2 = 0.02, xi3 = 0.03;
  for (int k = 0; k < 5000; ++k) {
    c.step(m, dt);
    ASSERT_FALSE(c.limited()) << "step " << k;
    const double n3 = xi3 + dt * (-p.dsc.k3 * xi3);
    const double n2 = xi2 + dt * (-p.dsc.k2 * xi2 + xi3);
    const double n1 = xi1 + dt * (-p.dsc.k1 * xi1 + p.dsc.f5_nominal_per_s * xi2);
    xi1 = n1;
    xi2 = n2;
    xi3 = n3;
    ASSERT_NEAR(c.state().xi3_radps, xi3, 1e-15) << "step " << k;
    ASSERT_NEAR(c.state().xi2_rad, xi2, 1e-15) << "step " << k;
    ASSERT_NEAR(c.state().xi1_rad, xi1, 1e-15) << "step " << k;
  }
  EXPECT_LT(std::abs(c.state().xi1_rad), 5e-3 * 0.01);  // decayed (5 s; xi1 is fed by xi2)
  EXPECT_LT(std::abs(c.state().xi2_rad), 1e-3 * 0.02);
  EXPECT_LT(std::abs(c.state().xi3_radps), 1e-6 * 0.03);
}

TEST(controller_cfdsc, RateLimitBoundsTheChangeOfTheDemand) {
  CfdscParams p = unlimited();
  p.delta_rate_max_radps = 60.0 * kDeg;
  p.dsc.zeta0 = 1.5;
  CommandFilteredDscNussbaum c(p);
  Measurement m;
  m.gamma_rad = -0.05;
  m.reference = reference_at(ReferenceParams{}, 0.0);
  const double dt = 1e-3;
  double previous = 0.0;  // the filter starts at rest at zero
  for (int k = 0; k < 100; ++k) {
    c.step(m, dt);
    const double v = c.demand_limited_rad();
    EXPECT_LE(std::abs(v - previous), 60.0 * kDeg * dt * (1.0 + 1e-12)) << "step " << k;
    previous = v;
  }
  EXPECT_TRUE(c.limited());
  EXPECT_NE(c.state().xi3_radps, 0.0);
}

// The dead-zone inverse sends the command whose dead-zone (3) output is the demand v.
TEST(controller_cfdsc, DeadZoneInverseGivesTheDemandThroughTheDeadZone) {
  CfdscParams p = unlimited();
  p.inverse = ActuatorInverse::kDeadZone;
  p.dead_zone_slope_right = 1.2;
  p.dead_zone_slope_left = 1.1;
  p.dead_zone_break_right_rad = 0.35;
  p.dead_zone_break_left_rad = 0.30;
  auto dead_zone = [&](double u) {
    if (u >= p.dead_zone_break_right_rad) return p.dead_zone_slope_right * (u - 0.35);
    if (u <= -p.dead_zone_break_left_rad) return p.dead_zone_slope_left * (u + 0.30);
    return 0.0;
  };
  int positive = 0, negative = 0;
  for (double gamma : {-0.05, -0.01, 0.0, 0.01, 0.05}) {
    CommandFilteredDscNussbaum c(p);
    Measurement m;
    m.gamma_rad = gamma;
    m.reference = reference_at(ReferenceParams{}, 0.0);
    const double u = c.step(m, 1e-3);
    const double v = c.demand_limited_rad();
    EXPECT_NEAR(dead_zone(u), v, 1e-15) << "gamma " << gamma;
    if (v > 0.0) ++positive;
    if (v < 0.0) ++negative;
  }
  EXPECT_GT(positive, 0);
  EXPECT_GT(negative, 0);
}

// The backlash inverse tracks its own model of the play (5): a demand that rises and falls is
// delivered through the same operator exactly.
TEST(controller_cfdsc, BacklashInverseDeliversTheDemandThroughThePlay) {
  CfdscParams p = unlimited();
  p.inverse = ActuatorInverse::kBacklash;
  p.dsc.zeta0 = 1.3;
  CommandFilteredDscNussbaum c(p);
  double y = p.backlash_initial_output_rad;  // a replica of the actuator's backlash stage
  const double dt = 1e-3;
  int delivered = 0;
  for (int k = 0; k < 3000; ++k) {
    Measurement m;
    m.t_s = k * dt;
    m.gamma_rad = 0.02 * std::sin(3.0 * m.t_s);  // moves the demand up and down
    m.reference = reference_at(ReferenceParams{}, m.t_s);
    const double u = c.step(m, dt);
    y = std::min(p.backlash_slope * (u - p.backlash_left_rad),
                 std::max(p.backlash_slope * (u - p.backlash_right_rad), y));
    ASSERT_NEAR(y, c.demand_limited_rad(), 1e-12) << "step " << k;
    ASSERT_NEAR(c.state().backlash_model_rad, y, 1e-15);
    ++delivered;
  }
  EXPECT_EQ(delivered, 3000);
}

TEST(controller_cfdsc, NanMeasurementHoldsALimitedFiniteCommandAndKeepsState) {
  CfdscParams p;  // +-25 deg, 60 deg/s
  CommandFilteredDscNussbaum c(p);
  Measurement m;
  m.reference = reference_at(ReferenceParams{}, 0.0);
  m.gamma_rad = 0.01;
  const double u0 = c.step(m, 1e-3);
  const CfdscState before = c.state();
  m.gamma_rad = std::nan("");
  const double u1 = c.step(m, 1e-3);
  EXPECT_TRUE(std::isfinite(u1));
  EXPECT_EQ(u1, u0);  // the guard holds the last command
  EXPECT_NE(c.diagnostics().guard_flags & kCommandNonFinite, 0u);
  EXPECT_EQ(c.state().dsc.zeta, before.dsc.zeta);
  EXPECT_EQ(c.state().xi3_radps, before.xi3_radps);
  EXPECT_EQ(c.state().v_prev_rad, before.v_prev_rad);
  // Invalid dt: states not advanced, command still finite and within the stop.
  m.gamma_rad = 0.01;
  const double u2 = c.step(m, 0.0);
  EXPECT_NE(c.diagnostics().guard_flags & kTimeStepInvalid, 0u);
  EXPECT_TRUE(std::isfinite(u2));
  EXPECT_LE(std::abs(u2), p.delta_max_rad);
  EXPECT_EQ(c.state().dsc.zeta, before.dsc.zeta);
}

TEST(controller_cfdsc, SameInputsGiveBitIdenticalOutputsAndResetRestarts) {
  CfdscParams p;
  p.inverse = ActuatorInverse::kDeadZone;
  p.delta_trim_rad = 18.5 * kDeg;
  CommandFilteredDscNussbaum a(p), b(p);
  testing::SimSetup setup;
  auto drive = [&](CommandFilteredDscNussbaum& c1, CommandFilteredDscNussbaum& c2) {
    testing::PlantState x{0.0, 0.0, 0.0};
    for (int k = 0; k < 3000; ++k) {
      const Measurement m = measurement_at(x, k * 1e-3);
      const double u1 = c1.step(m, 1e-3);
      const double u2 = c2.step(m, 1e-3);
      ASSERT_TRUE(bit_equal(u1, u2)) << "step " << k;
      ASSERT_TRUE(bit_equal(c1.state().xi3_radps, c2.state().xi3_radps));
      ASSERT_TRUE(bit_equal(c1.diagnostics().zeta, c2.diagnostics().zeta));
      const testing::PlantState dx =
          testing::plant_derivative(setup.plant, x, testing::dead_zone_48(u1), m.t_s, true);
      for (int i = 0; i < 3; ++i) x[i] += 1e-3 * dx[i];
    }
  };
  drive(a, b);
  a.reset();
  CommandFilteredDscNussbaum fresh(p);
  drive(a, fresh);
}

// Closed loop on the Section 5 case (untrimmed, dead zone (48), disturbances) with the law told
// its actuator: the dead-zone inverse, the nominal trim deflection as feed-forward and a +-25 deg,
// 60 deg/s command filter. Loose bounds only; the numbers are printed.
TEST(controller_cfdsc, ClosedLoopSectionFiveStaysBoundedAndTracks) {
  testing::SimSetup setup;
  const testing::PlantCoefficients& f = setup.plant;
  // Nominal trim at gamma = 0 from eq (1): gamma' = 0 gives theta, q' = 0 gives delta.
  const double theta_trim = (f.f6 + f.f4) / f.f5;
  const double delta_trim = -(f.f0 + f.f2 * theta_trim) / f.f3;
  CfdscParams p;
  p.inverse = ActuatorInverse::kDeadZone;
  p.delta_trim_rad = delta_trim;
  // The gains example9-deadzone-realistic.toml gives scheme 1, with zeta(0) = 1.15 (N = -1.3);
  // hil-sim on example9-deadzone.toml with this law: 0.95 deg RMS, within 1.25 deg for +-10 % on
  // any one gain (docs/controller.md).
  p.dsc.k1 = 0.95;
  p.dsc.k2 = 4.8;
  p.dsc.k3 = 1.3;
  p.dsc.tau2 = 0.022;
  p.dsc.tau3 = 0.048;
  p.dsc.v1 = p.dsc.v2 = p.dsc.v3 = 0.033;
  p.dsc.mu1 = p.dsc.mu2 = p.dsc.mu3 = 0.0045;
  p.dsc.sigma1 = p.dsc.sigma2 = p.dsc.sigma3 = p.dsc.sigma4 = p.dsc.sigma5 = p.dsc.sigma6 = 0.05;
  p.dsc.zeta0 = 1.15;
  // The first cut's form (the paper's (15), (19), (23) with the trim feed-forward): these gains
  // were tuned for it; with the model and cross terms on they give 15 deg RMS here.
  p.use_nominal_model = false;
  p.cross_terms = false;
  CommandFilteredDscNussbaum c(p);
  const testing::SimResult r = testing::simulate(c, setup, p.dsc.guard.command_limit_rad);
  std::cout << "[closed loop] law=cfdsc delta_trim_deg=" << delta_trim / kDeg
            << " rms_error_deg[5,20]=" << r.rms_error_deg
            << " max_error_deg[5,20]=" << r.max_abs_error_deg << " max_u_rad=" << r.max_abs_u_rad
            << "\n";
  EXPECT_TRUE(r.command_always_finite);
  EXPECT_TRUE(r.command_within_limit);
  EXPECT_TRUE(r.plant_state_finite);
  EXPECT_LT(r.rms_error_deg, 1.5);
  EXPECT_LT(r.max_abs_error_deg, 3.0);
  EXPECT_LT(r.max_abs_state, 1.0);
  // The command is the dead-zone inverse of a demand within +-25 deg: |u| <= 25/1.2 + 20 deg.
  EXPECT_LE(r.max_abs_u_rad, 25.0 * kDeg / 1.2 + 0.35 + 1e-12);
}

TEST(controller_cfdsc, WrongElevatorSignGivesOnlyFiniteLimitedCommands) {
  testing::SimSetup setup;
  setup.plant.f3 = -0.531;
  CfdscParams p;
  p.inverse = ActuatorInverse::kDeadZone;
  CommandFilteredDscNussbaum c(p);
  const testing::SimResult r = testing::simulate(c, setup, p.dsc.guard.command_limit_rad);
  EXPECT_TRUE(r.command_always_finite);
  EXPECT_TRUE(r.command_within_limit);
  EXPECT_TRUE(r.plant_state_finite);
  EXPECT_LE(r.max_abs_u_rad, 25.0 * kDeg / 1.2 + 0.35 + 1e-12);
}

}  // namespace
}  // namespace hil::controller

namespace hil::controller {
namespace {

// The nominal model's terms: with the model on, the trim feed-forward is not added and the demand
// at the nominal trim (gamma = gamma_d = 0, theta = alpha_trim, q = 0, gamma_d' = 0 at t = pi) is
// N(zeta0) (f0 + f2 alpha_trim + k-terms of the DSC errors): with N = -1/f3 and the errors zero
// it is the nominal trim deflection. Checked against the closed form of plant::trim.
TEST(controller_cfdsc, NominalModelDemandsTheTrimDeflectionAtTrim) {
  CfdscParams p = unlimited();
  p.use_nominal_model = true;
  p.cross_terms = true;
  p.dsc.gamma1 = p.dsc.gamma2 = p.dsc.gamma3 = 0.0;
  p.dsc.mu1 = p.dsc.mu2 = p.dsc.mu3 = 0.0;
  const double f3 = p.dsc.f3_nominal_per_s2;
  // zeta0 with N(zeta0) = -1/f3 (bisection on the lobe (1, 3) where N falls from 0).
  double lo = 1.0, hi = 2.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (nussbaum(mid) > -1.0 / f3 ? lo : hi) = mid;
  }
  p.dsc.zeta0 = 0.5 * (lo + hi);
  p.zeta_gain = 0.0;
  CommandFilteredDscNussbaum c(p);
  const double alpha_trim = (p.f6_nominal_radps + p.f4_nominal_per_s) / p.dsc.f5_nominal_per_s;
  const double delta_trim = -(p.f0_nominal_radps2 + p.f2_nominal_per_s2 * alpha_trim) / f3;
  ReferenceParams ref;
  ref.amplitude_rad = 0.0;  // gamma_d = 0, its derivatives 0
  Measurement m;
  m.gamma_rad = 0.0;
  m.theta_rad = alpha_trim;
  m.q_radps = 0.0;
  m.reference = reference_at(ref, 0.0);
  c.step(m, 1e-3);
  EXPECT_NEAR(c.demand_unlimited_rad(), delta_trim, 1e-9);
  EXPECT_NEAR(delta_trim, 18.53 * kDeg, 0.01 * kDeg);  // docs/plant.md, trim at gamma = 0
  EXPECT_NEAR(c.diagnostics().e2_rad, 0.0, 1e-12);     // alpha1 is the trim pitch: theta - alpha1
  // Without the model the same state asks for the trim feed-forward only (delta_trim_rad = 0).
  p.use_nominal_model = false;
  p.cross_terms = false;
  CommandFilteredDscNussbaum paper(p);
  paper.step(m, 1e-3);
  EXPECT_GT(std::abs(paper.demand_unlimited_rad() - delta_trim), 5.0 * kDeg);
}

// The middle step's command filter: a pitch-rate command above q_command_limit is clipped before
// (21), and the clipped part drives xi_2 on the next step (xi_2 += dt (alpha2_lim - alpha2)).
TEST(controller_cfdsc, PitchRateCommandLimitClipsAlphaTwoAndDrivesXiTwo) {
  CfdscParams p = unlimited();
  p.q_command_limit_radps = 1.0 * kDeg;
  CommandFilteredDscNussbaum c(p);
  Measurement m;
  m.gamma_rad = -0.05;  // far below the reference: alpha2 is many deg/s
  m.reference = reference_at(ReferenceParams{}, 0.0);
  const double dt = 1e-3;
  c.step(m, dt);
  const double alpha2 = c.diagnostics().alpha2_radps;
  ASSERT_GT(std::abs(alpha2), 1.0 * kDeg);
  // alpha3f starts on the limited command.
  EXPECT_EQ(c.diagnostics().alpha3f_radps, std::clamp(alpha2, -1.0 * kDeg, 1.0 * kDeg));
  const double lim = std::clamp(alpha2, -1.0 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(c.state().xi2_rad, dt * (lim - alpha2), 1e-15);
  // A limit that does not act leaves xi_2 at zero.
  CfdscParams q = unlimited();
  CommandFilteredDscNussbaum free_q(q);
  free_q.step(m, dt);
  EXPECT_EQ(free_q.state().xi2_rad, 0.0);
}

// zeta is projected onto [zeta_min, zeta_max]: a large error drives (24) far, the projection
// stops it at the bound; zeta_gain = 0 holds it.
TEST(controller_cfdsc, ZetaStaysInItsProjectionAndZeroGainHoldsIt) {
  CfdscParams p = unlimited();
  p.dsc.zeta0 = 1.3;
  p.zeta_min = 1.2;
  p.zeta_max = 1.31;
  p.zeta_gain = 1e4;
  CommandFilteredDscNussbaum c(p);
  Measurement m;
  m.gamma_rad = -0.05;
  m.q_radps = -0.5;
  m.reference = reference_at(ReferenceParams{}, 0.0);
  bool reached = false;
  for (int k = 0; k < 100; ++k) {
    c.step(m, 1e-3);
    ASSERT_GE(c.state().dsc.zeta, 1.2);
    ASSERT_LE(c.state().dsc.zeta, 1.31);
    reached = reached || c.state().dsc.zeta == 1.2 || c.state().dsc.zeta == 1.31;
  }
  EXPECT_TRUE(reached);
  p.zeta_gain = 0.0;
  CommandFilteredDscNussbaum held(p);
  for (int k = 0; k < 100; ++k) held.step(m, 1e-3);
  EXPECT_EQ(held.state().dsc.zeta, 1.3);
}

// The lead (lag s + 1)/(lead s + 1): on the first step the filter starts on the demand (v0 = d0);
// after a jump of the demand d0, v0 - d0 = (lag/lead)(d0 - l) with l the filter's state.
TEST(controller_cfdsc, LeadOnTheServoLagAmplifiesAChangeOfTheDemand) {
  CfdscParams p = unlimited();
  CommandFilteredDscNussbaum plain(p);
  p.lag_time_constant_s = 0.03;
  p.lead_time_constant_s = 0.005;
  CommandFilteredDscNussbaum led(p);
  Measurement m;
  m.reference = reference_at(ReferenceParams{}, 0.0);
  const double dt = 1e-3;
  EXPECT_EQ(led.step(m, dt), plain.step(m, dt));  // first step: no change yet
  m.gamma_rad = -0.01;                            // the demand jumps
  const double u_plain = plain.step(m, dt);
  const double u_led = led.step(m, dt);
  const double l = led.demand_unlimited_rad();
  ASSERT_NE(u_plain, 0.0);
  EXPECT_GT(std::abs(u_led), std::abs(u_plain));
  EXPECT_NE(l, u_plain);
}

}  // namespace
}  // namespace hil::controller

namespace hil::controller {
namespace {

// The gamma disturbance observer on a hand-driven state sequence: gamma follows eq (1)'s gamma
// equation under the nominal model (the law's own f's) plus a known d_1(t), integrated with
// forward Euler at the control period, and theta is a slow sinusoid. With g_k = F1(gamma_k) +
// f5 theta_k and a = exp(-l dt), the observer's step gives exactly
//   d1_hat[k+1] = a d1_hat[k] + (1 - a) d_1[k] + c (g_k + d_1[k]),   c = l dt - (1 - a),
// i.e. the ZOH first-order filter y[k+1] = a y[k] + (1 - a) d_1[k] of d_1 plus an error e' with
// |e'| <= c/(1 - a) max |gamma'|. Returns max |d1_hat - d_1| over the last `tail_s` seconds and
// max |gamma'|.
struct ObserverRun {
  double max_error = 0.0;
  double max_gamma_dot = 0.0;
};

template <typename Disturbance>
ObserverRun drive_observer(CommandFilteredDscNussbaum& c, Disturbance d1, double dt,
                           double duration_s, double tail_s) {
  const CfdscParams& p = c.params();
  const double f5 = p.dsc.f5_nominal_per_s;
  ObserverRun run;
  double gamma = 0.0;
  const int n = static_cast<int>(std::lround(duration_s / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    const double theta = 0.05 * std::sin(0.5 * t);
    Measurement m;
    m.t_s = t;
    m.gamma_rad = gamma;
    m.theta_rad = theta;
    m.reference = reference_at(ReferenceParams{}, t);
    c.step(m, dt);
    // The estimate of step k is from the measurements up to k - 1's step: compare with d_1[k-1].
    if (k > 0 && t >= duration_s - tail_s) {
      run.max_error =
          std::max(run.max_error, std::abs(c.disturbance_gamma_estimate_radps() - d1(t - dt)));
    }
    const double gamma_dot = -p.f6_nominal_radps - f5 * gamma -
                             p.f4_nominal_per_s * std::cos(gamma) + f5 * theta + d1(t);
    run.max_gamma_dot = std::max(run.max_gamma_dot, std::abs(gamma_dot));
    gamma += dt * gamma_dot;
  }
  return run;
}

CfdscParams with_observer(double bandwidth_per_s) {
  CfdscParams p;
  p.dob_gamma = true;
  p.dob_gamma_bandwidth_per_s = bandwidth_per_s;
  p.dob_gamma_limit_radps = 0.2;
  return p;
}

TEST(controller_cfdsc, DisturbanceObserverConvergesToAConstant) {
  const double l = 10.0, dt = 1e-3, d = 0.03;
  CommandFilteredDscNussbaum c(with_observer(l));
  const double duration = 3.0;  // a^k = exp(-l t) < 1e-13 by then
  const ObserverRun r = drive_observer(
      c, [&](double) { return d; }, dt, duration, 0.5);
  const double a = std::exp(-l * dt);
  const double c_err = l * dt - (1.0 - a);
  // The filter y of a constant is d (1 - a^k): within exp(-l 2.5) |d| at the start of the tail.
  const double bound =
      std::exp(-l * (duration - 0.5 - dt)) * d + c_err / (1.0 - a) * r.max_gamma_dot;
  std::cout << "[dob constant] max |d1_hat - d| = " << r.max_error << " rad/s, bound " << bound
            << "\n";
  EXPECT_LE(r.max_error, bound);
  EXPECT_LT(bound, 0.01 * d);  // the bound itself is tight: the estimate is within 1 % of d
}

TEST(controller_cfdsc, DisturbanceObserverFollowsASinusoidWithItsFilterLag) {
  const double l = 20.0, dt = 1e-3, amp = 0.02, w = 2.0;  // d_w of Section 5
  CommandFilteredDscNussbaum c(with_observer(l));
  const ObserverRun r = drive_observer(
      c, [&](double t) { return amp * std::sin(w * t); }, dt, 6.0, 3.2);
  // Steady state of the ZOH filter: y[k] = sum_j (1 - a) a^j d[k-1-j], compared with d[k-1]:
  // y[k] - d[k-1] = -a (1 - z^-1) / (1 - a z^-1) d[k-1], amplitude amp a |1 - z^-1| / |1 - a z^-1|
  // on z = e^{j w dt}; the transient a^k of the start (t >= 2.8 s) is below 1e-20.
  const double a = std::exp(-l * dt);
  const double c_err = l * dt - (1.0 - a);
  const double re = std::cos(w * dt), im = -std::sin(w * dt);  // z^-1
  const double num = std::hypot(1.0 - re, -im);
  const double den = std::hypot(1.0 - a * re, -a * im);
  const double lag_error = amp * a * num / den;
  const double bound = lag_error + c_err / (1.0 - a) * r.max_gamma_dot + 1e-12;
  std::cout << "[dob sinusoid] max |d1_hat - d_w| = " << r.max_error << " rad/s, bound " << bound
            << " (filter lag " << lag_error << ", continuous " << amp * w / std::hypot(w, l)
            << ")\n";
  EXPECT_LE(r.max_error, bound);
  // And it is the filter's lag, not better: a 0.1 rad/s error would be the sinusoid unestimated.
  EXPECT_GE(r.max_error, 0.9 * lag_error);
  // ... which is the continuous filter's w/sqrt(w^2 + l^2) to within its sampling (1 %).
  EXPECT_NEAR(lag_error, amp * w / std::hypot(w, l), 0.02 * amp * w / std::hypot(w, l));
}

TEST(controller_cfdsc, DisturbanceObserverEstimateIsBoundedByItsLimit) {
  CfdscParams p = with_observer(50.0);
  p.dob_gamma_limit_radps = 0.01;
  CommandFilteredDscNussbaum c(p);
  const ObserverRun r = drive_observer(
      c, [](double) { return 0.05; }, 1e-3, 1.0, 0.5);
  EXPECT_EQ(c.disturbance_gamma_estimate_radps(), 0.01);
  EXPECT_NEAR(r.max_error, 0.04, 1e-12);
}

// Off by default; then its parameters change nothing and its state stays 0: the law's commands
// are the ones of the law before the observer existed (bit for bit; the scheme 1 comparison above
// runs with the default, observer off).
TEST(controller_cfdsc, DisturbanceObserverIsOffByDefaultAndThenChangesNothing) {
  EXPECT_FALSE(CfdscParams{}.dob_gamma);
  CfdscParams other;
  other.dob_gamma_bandwidth_per_s = 77.0;
  other.dob_gamma_limit_radps = 3.0;
  CommandFilteredDscNussbaum a(CfdscParams{}), b(other);
  testing::SimSetup setup;
  testing::PlantState x{0.0, 0.0, 0.0};
  for (int k = 0; k < 3000; ++k) {
    const Measurement m = measurement_at(x, k * 1e-3);
    const double ua = a.step(m, 1e-3);
    const double ub = b.step(m, 1e-3);
    ASSERT_TRUE(bit_equal(ua, ub)) << "step " << k;
    ASSERT_EQ(a.disturbance_gamma_estimate_radps(), 0.0);
    ASSERT_EQ(a.state().dob_gamma_z_radps, 0.0);
    const testing::PlantState dx =
        testing::plant_derivative(setup.plant, x, testing::dead_zone_48(ua), m.t_s, true);
    for (int i = 0; i < 3; ++i) x[i] += 1e-3 * dx[i];
  }
  auto throws = [](auto mutate) {
    CfdscParams p;
    mutate(p);
    EXPECT_THROW(CommandFilteredDscNussbaum c(p), std::invalid_argument);
  };
  throws([](CfdscParams& p) { p.dob_gamma_bandwidth_per_s = 0.0; });
  throws([](CfdscParams& p) { p.dob_gamma_limit_radps = std::nan(""); });
  throws([](CfdscParams& p) { p.dob_q_bandwidth_per_s = -1.0; });
  throws([](CfdscParams& p) { p.dob_q_limit_radps2 = 0.0; });
  EXPECT_FALSE(CfdscParams{}.dob_q);
  EXPECT_EQ(a.disturbance_q_estimate_radps2(), 0.0);
  EXPECT_EQ(a.state().dob_q_z_radps2, 0.0);
  EXPECT_EQ(a.state().dob_delta_model_rad, 0.0);
}

// The q observer on a hand-driven sequence: q follows q' = F3 + b3 delta + d_3 with a constant d_3
// and delta the law's own limited demand through the 0.03 s lag (the model the observer uses, so
// the only errors are its filter and discretisation: |d3_hat - d_3| <= a^k |d_3| + c/(1 - a)
// max |q'|, as for the gamma observer). gamma, theta are held; the law's demand moves delta.
TEST(controller_cfdsc, QDisturbanceObserverConvergesToAConstant) {
  CfdscParams p = unlimited();
  p.lag_time_constant_s = 0.03;
  p.dob_q = true;
  p.dob_q_bandwidth_per_s = 10.0;
  p.dob_q_limit_radps2 = 1.0;
  CommandFilteredDscNussbaum c(p);
  const double dt = 1e-3, d3 = 0.05, l = 10.0;
  double q = 0.0, lag = 0.0, max_q_dot = 0.0, max_error = 0.0;
  const double gain = 1.0 - std::exp(-dt / 0.03);
  for (int k = 0; k <= 3000; ++k) {
    Measurement m;
    m.t_s = k * dt;
    m.gamma_rad = 0.01;
    m.theta_rad = 0.04;
    m.q_radps = q;
    m.reference = reference_at(ReferenceParams{}, m.t_s);
    c.step(m, dt);
    if (m.t_s >= 2.5)
      max_error = std::max(max_error, std::abs(c.disturbance_q_estimate_radps2() - d3));
    lag += (c.demand_limited_rad() - lag) * gain;
    ASSERT_NEAR(c.state().dob_delta_model_rad, lag, 1e-15) << "step " << k;
    const double q_dot = p.f0_nominal_radps2 + p.f1_nominal_per_s * q +
                         p.f2_nominal_per_s2 * (0.04 - 0.01) + p.dsc.f3_nominal_per_s2 * lag + d3;
    max_q_dot = std::max(max_q_dot, std::abs(q_dot));
    q += dt * q_dot;
  }
  const double a = std::exp(-l * dt);
  const double bound = std::exp(-l * 2.5) * d3 + (l * dt - (1.0 - a)) / (1.0 - a) * max_q_dot;
  std::cout << "[dob q constant] max |d3_hat - d3| = " << max_error << " rad/s^2, bound " << bound
            << "\n";
  EXPECT_LE(max_error, bound);
  EXPECT_LT(bound, 0.1 * d3);  // the law swings delta (q' up to ~0.3 rad/s^2): the c term
}

// A non-finite gamma or theta does not reach the observer's state: the step is rejected (state
// kept, kStateNonFinite), the estimate fed forward is finite, and the next finite steps give the
// estimates of a twin that never saw the bad samples.
TEST(controller_cfdsc, NonFiniteMeasurementDoesNotPoisonTheObserver) {
  CfdscParams p = with_observer(20.0);
  p.dob_q = true;
  CommandFilteredDscNussbaum c(p), twin(p);
  Measurement m;
  m.reference = reference_at(ReferenceParams{}, 0.0);
  for (int k = 0; k < 200; ++k) {
    m.gamma_rad = 0.001 * k;  // gamma' = 1 rad/s with theta = 0: a nonzero estimate
    m.theta_rad = 0.0;
    c.step(m, 1e-3);
    twin.step(m, 1e-3);
  }
  const double z = c.state().dob_gamma_z_radps;
  const double zq = c.state().dob_q_z_radps2;
  ASSERT_NE(c.disturbance_gamma_estimate_radps(), 0.0);
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    for (int which = 0; which < 2; ++which) {
      Measurement b = m;
      (which == 0 ? b.gamma_rad : b.theta_rad) = bad;
      const double u = c.step(b, 1e-3);
      EXPECT_TRUE(std::isfinite(u));
      EXPECT_TRUE(std::isfinite(c.disturbance_gamma_estimate_radps()));
      EXPECT_EQ(c.state().dob_gamma_z_radps, z);
      EXPECT_EQ(c.state().dob_q_z_radps2, zq);
      EXPECT_TRUE(std::isfinite(c.disturbance_q_estimate_radps2()));
      EXPECT_NE(c.diagnostics().guard_flags & (kStateNonFinite | kCommandNonFinite), 0u);
    }
  }
  for (int k = 200; k < 300; ++k) {
    m.gamma_rad = 0.001 * k;
    c.step(m, 1e-3);
    twin.step(m, 1e-3);
    ASSERT_TRUE(
        bit_equal(c.disturbance_gamma_estimate_radps(), twin.disturbance_gamma_estimate_radps()))
        << "step " << k;
    ASSERT_TRUE(bit_equal(c.state().dob_gamma_z_radps, twin.state().dob_gamma_z_radps));
    ASSERT_TRUE(bit_equal(c.disturbance_q_estimate_radps2(), twin.disturbance_q_estimate_radps2()));
  }
  // reset() restarts it: the first estimate is 0 again.
  c.reset();
  c.step(m, 1e-3);
  EXPECT_EQ(c.disturbance_gamma_estimate_radps(), 0.0);
}

// The trimmed closed loop (a stabiliser-trimmed Section 5 aircraft: f0 = -f2 alpha_trim, so the
// elevator trims at zero; the realistic chain dead zone (48), +-25 deg, 0.03 s lag, 60 deg/s; the
// Section 5 disturbances), with the tuned block of the trimmed example files: the observer must
// make the law better, in RMS and in max, than the same law without it.
testing::SimResult simulate_trimmed_servo(CommandFilteredDscNussbaum& c) {
  testing::PlantCoefficients f;
  const double alpha_trim = (f.f6 + f.f4) / f.f5;
  f.f0 = -f.f2 * alpha_trim;
  const double dt = 1e-3;
  testing::PlantState x{0.0, 0.0, 0.0};
  double lag = 0.0, delta = 0.0;  // the chain's lag and rate-limit stages, at rest at zero
  testing::SimResult r;
  double sum_sq = 0.0;
  int n_eval = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * dt;
    const Measurement m = measurement_at(x, t);
    const double u = c.step(m, dt);
    r.command_always_finite = r.command_always_finite && std::isfinite(u);
    r.max_abs_u_rad = std::max(r.max_abs_u_rad, std::abs(u));
    if (t >= 5.0) {
      const double e = (x[0] - m.reference.gamma_d_rad) / kDeg;
      sum_sq += e * e;
      ++n_eval;
      r.max_abs_error_deg = std::max(r.max_abs_error_deg, std::abs(e));
    }
    const double sat = std::clamp(testing::dead_zone_48(u), -25.0 * kDeg, 25.0 * kDeg);
    lag += (sat - lag) * (1.0 - std::exp(-dt / 0.03));
    delta += std::clamp(lag - delta, -60.0 * kDeg * dt, 60.0 * kDeg * dt);
    const testing::PlantState dx = testing::plant_derivative(f, x, delta, t, true);
    for (int i = 0; i < 3; ++i) x[i] += dt * dx[i];
    for (double xi : x) r.plant_state_finite = r.plant_state_finite && std::isfinite(xi);
  }
  r.rms_error_deg = std::sqrt(sum_sq / n_eval);
  return r;
}

CfdscParams trimmed_tuned(bool observer) {
  testing::PlantCoefficients f;
  CfdscParams p;
  p.inverse = ActuatorInverse::kDeadZone;
  p.f0_nominal_radps2 = -f.f2 * (f.f6 + f.f4) / f.f5;
  p.f1_nominal_per_s = f.f1;
  p.f2_nominal_per_s2 = f.f2;
  p.f4_nominal_per_s = f.f4;
  p.f6_nominal_radps = f.f6;
  p.dsc.f5_nominal_per_s = f.f5;
  p.dsc.f3_nominal_per_s2 = f.f3;
  p.lag_time_constant_s = 0.03;
  p.dsc.guard.command_limit_rad = 47.0 * kDeg;  // above the inverse's largest command
  // The scenario defaults (scenario/src/scenario_factories.cpp, scenario_cfdsc_defaults), which the
  // trimmed examples run; zeta0 = the root of N(zeta0) = -1/f3_nominal there.
  p.dsc.k1 = 0.8;
  p.dsc.k2 = 1.25;
  p.dsc.k3 = 3.0;
  p.dsc.tau2 = 0.01;
  p.dsc.tau3 = 0.01;
  p.dsc.zeta0 = 1.254982940323316;
  p.zeta_min = 1.1;
  p.zeta_max = 2.0;
  p.q_command_limit_radps = 15.0 * kDeg;
  p.dob_gamma = observer;
  p.dob_gamma_bandwidth_per_s = 30.0;
  p.dob_q = observer;
  p.dob_q_bandwidth_per_s = 2.0;
  return p;
}

TEST(controller_cfdsc, ObserverMakesTheTrimmedServoLoopBetter) {
  CommandFilteredDscNussbaum without(trimmed_tuned(false)), with(trimmed_tuned(true));
  const testing::SimResult r0 = simulate_trimmed_servo(without);
  const testing::SimResult r1 = simulate_trimmed_servo(with);
  std::cout << "[trimmed servo loop] cfdsc without observer rms/max = " << r0.rms_error_deg << " / "
            << r0.max_abs_error_deg << " deg, with = " << r1.rms_error_deg << " / "
            << r1.max_abs_error_deg << " deg\n";
  ASSERT_TRUE(r1.command_always_finite);
  ASSERT_TRUE(r1.plant_state_finite);
  EXPECT_LE(r1.max_abs_u_rad, 25.0 * kDeg / 1.2 + 0.35 + 1e-12);
  // Better by a clear margin (hil-sim on the scenario files with and without the observers: see
  // docs/controller.md), not by noise.
  EXPECT_LT(r1.rms_error_deg, 0.5 * r0.rms_error_deg);
  EXPECT_LT(r1.max_abs_error_deg, r0.max_abs_error_deg);
}

}  // namespace
}  // namespace hil::controller
