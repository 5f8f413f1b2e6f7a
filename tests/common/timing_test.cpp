// DurationHistogram: percentiles at 1 us resolution, exact maximum, coarse bins as the IDL
// documents.
#include <gtest/gtest.h>

#include "hil/common/timing.hpp"

using hil::common::DurationHistogram;

TEST(DurationHistogram, EmptyIsAllZero) {
  const DurationHistogram h;
  const auto s = h.stats();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p50_ns, 0);
  EXPECT_EQ(s.p99_ns, 0);
  EXPECT_EQ(s.max_ns, 0);
}

TEST(DurationHistogram, PercentilesAreBinUpperEdgesCappedAtTheMaximum) {
  DurationHistogram h;
  for (int i = 1; i <= 100; ++i) h.add(i * 1000 - 500);  // 0.5 us, 1.5 us, ... 99.5 us
  const auto s = h.stats();
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.p50_ns, 50'000);  // the 50th sample, 49.5 us, lies in (49, 50] us
  EXPECT_EQ(s.p99_ns, 99'000);
  EXPECT_EQ(s.max_ns, 99'500);
  EXPECT_EQ(h.quantile_ns(1.0), 99'500);  // the last bin's edge (100 us) is capped at the max
}

TEST(DurationHistogram, NegativeCountsAsZeroAndLongDurationsKeepTheExactMaximum) {
  DurationHistogram h;
  h.add(-5);
  h.add(25'000'000);     // 25 ms: the 100 us range
  h.add(3'000'000'000);  // 3 s: overflow
  const auto s = h.stats();
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(h.quantile_ns(0.33), 1'000);  // 0 lies in the first bin, (0, 1] us
  EXPECT_EQ(h.quantile_ns(0.6), 25'000'000);
  EXPECT_EQ(s.max_ns, 3'000'000'000);
  EXPECT_EQ(s.coarse[0], 1u);   // <= 1 us
  EXPECT_EQ(s.coarse[14], 1u);  // (20, 50] ms
  EXPECT_EQ(s.coarse[15], 1u);  // > 50 ms
}

TEST(DurationHistogram, CoarseBinEdgesAreInclusive) {
  DurationHistogram h;
  h.add(100'000);  // exactly 100 us: bin (50, 100] us, index 6
  h.add(100'001);  // just above: (100, 200] us, index 7
  const auto s = h.stats();
  EXPECT_EQ(s.coarse[6], 1u);
  EXPECT_EQ(s.coarse[7], 1u);
}
