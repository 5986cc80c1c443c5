#include "spray/control/job_totals.hpp"

#include <gtest/gtest.h>

#include <cmath>

using spray::control::JobTotalsConfig;
using spray::control::JobTotalsCounter;

namespace {
JobTotalsConfig iso03() {
  JobTotalsConfig c;
  c.nozzle.q_ref_lpm = 1.2;  // ISO 03 at 3 bar
  c.spacing_m = 0.5;
  return c;
}
}  // namespace

TEST(JobTotals, OneMinuteAtReferencePressureAndTwoMetresPerSecond) {
  JobTotalsCounter c(iso03());
  for (int i = 0; i < 60000; ++i) c.step(0.001, 3.0, 2.0, 12);
  // 12 nozzles × 1.2 L/min for a minute; 2 m/s × 60 s × 6 m of boom.
  EXPECT_NEAR(c.totals().volume_l, 14.4, 1e-6);
  EXPECT_NEAR(c.totals().area_ha, 720.0 * 1e-4, 1e-9);
  EXPECT_NEAR(c.totals().spraying_s, 60.0, 1e-6);
  // The rate these imply is the one 000 eq. (1) gives at 3 bar: 14.4 L / 0.072 ha = 200 L/ha.
  EXPECT_NEAR(c.totals().volume_l / c.totals().area_ha, 200.0, 1e-6);
}

TEST(JobTotals, FlowFollowsTheSquareRootOfTheMeasuredPressure) {
  JobTotalsCounter c(iso03());
  c.step(60.0, 12.0, 1.0, 1);  // 4× the reference pressure: twice the flow
  EXPECT_NEAR(c.totals().volume_l, 2.4, 1e-9);
}

TEST(JobTotals, NothingCountsWithoutOpenNozzlesOrMeasuredPressure) {
  JobTotalsCounter c(iso03());
  c.step(1.0, 3.0, 2.0, 0);                    // sections closed (by feedback)
  c.step(1.0, std::nan(""), 2.0, 12);          // pressure stale or invalid
  c.step(1.0, 0.2, 2.0, 12);                   // below the anti-drip checks
  c.step(-1.0, 3.0, 2.0, 12);                  // no time
  EXPECT_EQ(c.totals().volume_l, 0.0);
  EXPECT_EQ(c.totals().area_ha, 0.0);
  EXPECT_EQ(c.totals().spraying_s, 0.0);
}

TEST(JobTotals, StandingStillSpraysVolumeButNoArea) {
  JobTotalsCounter c(iso03());
  c.step(10.0, 3.0, 0.0, 4);
  c.step(10.0, 3.0, std::nan(""), 4);
  EXPECT_GT(c.totals().volume_l, 0.0);
  EXPECT_NEAR(c.totals().spraying_s, 20.0, 1e-12);
  EXPECT_EQ(c.totals().area_ha, 0.0);
}

TEST(JobTotals, ResetStartsANewJob) {
  JobTotalsCounter c(iso03());
  c.step(1.0, 3.0, 2.0, 12);
  c.reset();
  EXPECT_EQ(c.totals().volume_l, 0.0);
}
