#include "spray/telemetry_tool/arrival_stats.hpp"

#include <gtest/gtest.h>

namespace spray::daemon {
namespace {

TEST(ArrivalStats, EmptyAndSingleHaveNoRateOrGap) {
  ArrivalStats s;
  EXPECT_EQ(s.mean_rate_hz(), 0.0);
  s.on_arrival(5);
  EXPECT_EQ(s.count(), 1u);
  EXPECT_EQ(s.mean_rate_hz(), 0.0);
  EXPECT_EQ(s.max_gap_ms(), 0.0);
}

TEST(ArrivalStats, MeanRateAndLargestGap) {
  ArrivalStats s;
  int64_t t = 0;
  for (int i = 0; i < 100; ++i) {
    s.on_arrival(t);
    t += (i == 50) ? 35'000'000 : 10'000'000;  // one late sample
  }
  EXPECT_EQ(s.count(), 100u);
  EXPECT_DOUBLE_EQ(s.max_gap_ms(), 35.0);
  EXPECT_NEAR(s.max_gap_at_s(), 0.535, 1e-12);
  EXPECT_NEAR(s.mean_rate_hz(), 99.0 / 1.015, 1e-9);
}

}  // namespace
}  // namespace spray::daemon
