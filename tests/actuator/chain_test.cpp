#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "hil/actuator/chain.hpp"
#include "hil/actuator/stages.hpp"

namespace hil::actuator {
namespace {

constexpr double kDt = 1e-3;

TEST(actuator_chain, EmptyChainIsIdentity) {
  Chain chain;
  EXPECT_EQ(chain.size(), 0u);
  for (double u : {-3.0, 0.0, 0.123}) EXPECT_EQ(chain.step(u, 0.0, kDt), u);
  EXPECT_EQ(chain.status(), 0u);
}

Chain dead_zone_saturation_rate_lag() {
  Chain chain;
  chain.add(std::make_unique<DeadZone>(DeadZoneParams{}));
  chain.add(std::make_unique<Saturation>(SaturationParams{}));
  chain.add(std::make_unique<RateLimit>(RateLimitParams{}));
  chain.add(std::make_unique<FirstOrderLag>(LagParams{}));
  return chain;
}

// dead zone -> saturation -> rate limit -> lag equals the stages applied by hand in that order.
TEST(actuator_chain, CompositionInOrder) {
  Chain chain = dead_zone_saturation_rate_lag();
  ASSERT_EQ(chain.size(), 4u);
  EXPECT_STREQ(chain.stage(0).name(), "dead_zone");
  EXPECT_STREQ(chain.stage(1).name(), "saturation");
  EXPECT_STREQ(chain.stage(2).name(), "rate_limit");
  EXPECT_STREQ(chain.stage(3).name(), "lag");
  DeadZone dz(DeadZoneParams{});
  Saturation sat(SaturationParams{});
  RateLimit rate(RateLimitParams{});
  FirstOrderLag lag(LagParams{});
  for (int i = 0; i < 3000; ++i) {
    const double t = i * kDt;
    const double u = 1.2 * std::sin(2.0 * t);  // through the dead band and into saturation
    const double by_hand =
        lag.step(rate.step(sat.step(dz.step(u, t, kDt), t, kDt), t, kDt), t, kDt);
    EXPECT_EQ(chain.step(u, t, kDt), by_hand) << "t = " << t;
    EXPECT_EQ(chain.status(), dz.status() | sat.status() | rate.status() | lag.status());
  }
}

TEST(actuator_chain, OrderMatters) {
  Chain dz_then_sat;
  dz_then_sat.add(std::make_unique<DeadZone>(DeadZoneParams{}));
  dz_then_sat.add(std::make_unique<Saturation>(SaturationParams{-0.2, 0.2}));
  Chain sat_then_dz;
  sat_then_dz.add(std::make_unique<Saturation>(SaturationParams{-0.2, 0.2}));
  sat_then_dz.add(std::make_unique<DeadZone>(DeadZoneParams{}));
  EXPECT_EQ(dz_then_sat.step(0.6, 0, kDt), 0.2);  // 1.2 (0.6 - 0.35) = 0.3, clamped to 0.2
  EXPECT_EQ(dz_then_sat.status(), kSaturated);
  EXPECT_EQ(sat_then_dz.step(0.6, 0, kDt), 0.0);  // clamped to 0.2, inside the dead band
  EXPECT_EQ(sat_then_dz.status(), kSaturated | kInDeadBand);
}

TEST(actuator_chain, StatusIsTheOrOfTheStagesAndResetClearsState) {
  Chain chain = dead_zone_saturation_rate_lag();
  chain.step(0.1, 0, kDt);
  EXPECT_EQ(chain.status(), kInDeadBand);
  chain.step(2.0, kDt, kDt);  // dead zone passes 1.98, saturated to 25 deg, then rate limited
  EXPECT_EQ(chain.status(), kSaturated | kRateLimited);
  chain.reset();
  EXPECT_EQ(chain.status(), 0u);
  Chain fresh = dead_zone_saturation_rate_lag();
  EXPECT_EQ(chain.step(0.5, 0, kDt), fresh.step(0.5, 0, kDt));
}

TEST(actuator_chain, BadUseThrows) {
  Chain chain;
  EXPECT_THROW(chain.add(nullptr), std::invalid_argument);
  EXPECT_THROW(chain.stage(0), std::out_of_range);
  Chain moved = dead_zone_saturation_rate_lag();
  Chain target = std::move(moved);  // move-only, as the scenario factory returns it by value
  EXPECT_EQ(target.size(), 4u);
}

}  // namespace
}  // namespace hil::actuator
