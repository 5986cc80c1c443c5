#include "spray/gnss/gnss_monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace spray::gnss;

namespace {
GnssFix fix(FixQuality q, double eph = 0.02) {
  GnssFix f;
  f.mode = q == FixQuality::kNone ? FixMode::kNoFix : FixMode::k3d;
  f.quality = q;
  f.lat_deg = 52.0;
  f.lon_deg = 5.0;
  f.eph_m = eph;
  return f;
}

// Feeds n fixes at 10 Hz while driving at speed; returns the end time and odometer.
struct Drive {
  GnssMonitor& m;
  double t = 0.0, odo = 0.0, speed = 2.8;
  void fixes(int n, const GnssFix& f) {
    for (int i = 0; i < n; ++i) {
      t += 0.1;
      odo += speed * 0.1;
      m.on_fix(t, odo, f);
    }
  }
  void silence(double seconds) {
    for (double s = 0.0; s < seconds; s += 0.1) {
      t += 0.1;
      odo += speed * 0.1;
      m.tick(t, odo);
    }
  }
};
}  // namespace

TEST(GnssMonitor, StartsClosedUntilEnoughGoodFixes) {
  GnssMonitor m{MonitorConfig{}};
  EXPECT_EQ(m.state(), GnssState::kClosed);
  EXPECT_EQ(m.reason(), GnssReason::kNoFixYet);
  Drive d{m};
  d.fixes(2, fix(FixQuality::kRtkFixed));
  EXPECT_FALSE(m.position_usable());
  d.fixes(1, fix(FixQuality::kRtkFixed));
  EXPECT_EQ(m.state(), GnssState::kOk);
  EXPECT_FALSE(m.fault());
}

TEST(GnssMonitor, LostFixHoldsForTheStatedDistanceThenCloses) {
  MonitorConfig c;
  c.hold_distance_m = 1.5;
  GnssMonitor m{c};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  ASSERT_EQ(m.state(), GnssState::kOk);
  d.fixes(1, fix(FixQuality::kNone));
  const double lost_at = d.odo;  // the first fix without a position
  EXPECT_EQ(m.state(), GnssState::kHolding);
  EXPECT_EQ(m.reason(), GnssReason::kNoFix);
  EXPECT_TRUE(m.fault());
  EXPECT_EQ(m.faults(), 1u);
  while (m.state() == GnssState::kHolding) d.fixes(1, fix(FixQuality::kNone));
  EXPECT_EQ(m.state(), GnssState::kClosed);
  // Closed once the hold distance is travelled, not a fix later (0.28 m per fix here).
  EXPECT_GE(d.odo - lost_at, 1.5);
  EXPECT_LT(d.odo - lost_at, 1.5 + 0.28 + 1e-9);
  EXPECT_EQ(m.hold_left_m(), 0.0);
}

TEST(GnssMonitor, StandingStillHoldsWithoutClosing) {
  GnssMonitor m{MonitorConfig{}};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  d.speed = 0.0;
  d.fixes(50, fix(FixQuality::kNone));
  EXPECT_EQ(m.state(), GnssState::kHolding);  // the rule is distance, not time
  EXPECT_DOUBLE_EQ(m.hold_left_m(), 2.0);
}

TEST(GnssMonitor, QualityBelowRequirementIsAFault) {
  GnssMonitor m{MonitorConfig{}};  // RTK fixed required
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  d.fixes(1, fix(FixQuality::kDgps, 0.5));
  EXPECT_EQ(m.state(), GnssState::kHolding);
  EXPECT_EQ(m.reason(), GnssReason::kQualityBelow);
}

TEST(GnssMonitor, DegradedFixMeetingTheRequirementWarns) {
  MonitorConfig c;
  c.required = FixQuality::kRtkFloat;
  GnssMonitor m{c};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  ASSERT_EQ(m.state(), GnssState::kOk);
  d.fixes(1, fix(FixQuality::kRtkFloat, 0.05));
  EXPECT_EQ(m.state(), GnssState::kWarning);
  EXPECT_EQ(m.reason(), GnssReason::kQualityDegraded);
  EXPECT_TRUE(m.position_usable());
  d.fixes(1, fix(FixQuality::kRtkFixed, 0.30));
  EXPECT_EQ(m.reason(), GnssReason::kEphHigh);
  d.fixes(1, fix(FixQuality::kRtkFixed, 0.02));
  EXPECT_EQ(m.state(), GnssState::kOk);
}

TEST(GnssMonitor, SilenceIsALossAfterTheTimeout) {
  GnssMonitor m{MonitorConfig{}};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  d.silence(0.45);
  EXPECT_EQ(m.state(), GnssState::kOk);
  d.silence(0.2);
  EXPECT_EQ(m.state(), GnssState::kHolding);
  EXPECT_EQ(m.reason(), GnssReason::kStale);
  d.silence(2.0);  // 5.6 m at 2.8 m/s
  EXPECT_EQ(m.state(), GnssState::kClosed);
}

TEST(GnssMonitor, RestoredFixResumesAfterTheRestoreCount) {
  GnssMonitor m{MonitorConfig{}};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  d.fixes(20, fix(FixQuality::kNone));
  ASSERT_EQ(m.state(), GnssState::kClosed);
  d.fixes(2, fix(FixQuality::kRtkFixed));
  EXPECT_EQ(m.state(), GnssState::kClosed);
  d.fixes(1, fix(FixQuality::kNone));  // a bad fix restarts the count
  d.fixes(2, fix(FixQuality::kRtkFixed));
  EXPECT_TRUE(m.fault());
  d.fixes(1, fix(FixQuality::kRtkFixed));
  EXPECT_EQ(m.state(), GnssState::kOk);
  EXPECT_EQ(m.faults(), 1u);
  d.fixes(1, fix(FixQuality::kNone));
  EXPECT_EQ(m.faults(), 2u);  // a new loss is a new hold from full distance
  EXPECT_NEAR(m.hold_left_m(), 2.0, 1e-9);
}

TEST(GnssMonitor, NonFinitePositionIsNoFix) {
  GnssMonitor m{MonitorConfig{}};
  Drive d{m};
  d.fixes(5, fix(FixQuality::kRtkFixed));
  GnssFix f = fix(FixQuality::kRtkFixed);
  f.lat_deg = std::nan("");
  d.fixes(1, f);
  EXPECT_EQ(m.reason(), GnssReason::kNoFix);
}

TEST(GnssMonitor, BadConfigIsRejectedWithTheKey) {
  MonitorConfig c;
  c.hold_distance_m = -1.0;
  try {
    GnssMonitor m{c};
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hold_distance_m"), std::string::npos);
  }
  c = MonitorConfig{};
  c.required = FixQuality::kNone;
  EXPECT_THROW(GnssMonitor{c}, std::invalid_argument);
}

TEST(GnssFix, QualityNamesAndGgaIndicatorsRoundTrip) {
  for (auto q : {FixQuality::kGps, FixQuality::kDgps, FixQuality::kRtkFloat, FixQuality::kRtkFixed}) {
    EXPECT_EQ(parse_fix_quality(fix_quality_name(q)), q);
    EXPECT_EQ(quality_from_gga(gga_indicator(q)), q);
  }
  EXPECT_EQ(parse_fix_quality("rtk"), FixQuality::kRtkFixed);  // the job file's [gnss] names
  EXPECT_EQ(parse_fix_quality("float"), FixQuality::kRtkFloat);
  EXPECT_FALSE(parse_fix_quality("rtk_fix").has_value());
  EXPECT_EQ(quality_from_gga(6), FixQuality::kNone);
  EXPECT_LT(FixQuality::kDgps, FixQuality::kRtkFloat);
}
