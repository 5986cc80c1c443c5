#include "spray/record/as_applied.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace spray::record;

namespace {
AsAppliedSample at(double t, double x, double p, std::uint64_t open, double v = 2.0) {
  AsAppliedSample s;
  s.t_s = t;
  s.x = x;
  s.y = 0.0;
  s.heading_rad = 0.0;
  s.speed_mps = v;
  s.pressure_bar = p;
  s.target_rate_lpha = 180.0;
  s.fix_quality = 4;
  s.section_open = open;
  return s;
}
}  // namespace

TEST(AppliedRate, FromMeasuredPressureAndSpeed) {
  const spray::control::NozzleModel n{1.2, 3.0};  // ISO 03
  // 1.2 L/min per nozzle at 3 bar, 0.5 m spacing, 2 m/s: 1.2·10⁴/(2·0.5·60) = 200 L/ha.
  EXPECT_NEAR(applied_rate_lpha(n, 3.0, 2.0, 0.5, true), 200.0, 1e-9);
  // Four times the pressure doubles the flow.
  EXPECT_NEAR(applied_rate_lpha(n, 12.0, 2.0, 0.5, true), 400.0, 1e-9);
  EXPECT_EQ(applied_rate_lpha(n, 3.0, 2.0, 0.5, false), 0.0);  // feedback closed
  EXPECT_EQ(applied_rate_lpha(n, 3.0, 0.0, 0.5, true), 0.0);   // standing: no rate defined
  EXPECT_EQ(applied_rate_lpha(n, -1.0, 2.0, 0.5, true), 0.0);
}

TEST(IntervalAggregator, OnePolygonPerOpenSectionPerSecond) {
  const BoomGeometry boom = regular_boom(2, 4, 0.5, {1.2, 3.0});  // two 2 m sections
  IntervalAggregator agg(boom, "job", "rig");
  for (int k = 0; k <= 30; ++k) agg.add(at(1000.0 + 0.1 * k, 0.2 * k, 3.0, 0b01));
  const auto recs = agg.take();
  ASSERT_EQ(recs.size(), 3U);  // section 0 only, three whole seconds
  for (const auto& r : recs) {
    EXPECT_EQ(r.section, 0);
    EXPECT_NEAR(r.t_end_s - r.t_start_s, 1.0, 1e-6);
    EXPECT_NEAR(r.area_m2, 2.0 * 2.0, 1e-6);           // 2 m wide, 2 m travelled
    EXPECT_NEAR(ring_area_m2(r.ring), r.area_m2, 1e-6);  // CCW, same area as width × distance
    EXPECT_NEAR(r.applied_rate_lpha, 200.0, 1e-6);
    EXPECT_NEAR(r.volume_l, 4 * 1.2 / 60.0, 1e-9);
    EXPECT_EQ(r.fix_quality, 4);
    EXPECT_NEAR(r.target_rate_lpha, 180.0, 1e-9);
  }
  // Section 0 is the left one: its strip lies at y ∈ [0, 2].
  for (const auto& p : recs[0].ring) EXPECT_GE(p.y, -1e-9);
}

TEST(IntervalAggregator, ClosingFeedbackEndsTheStripEarly) {
  IntervalAggregator agg(regular_boom(1, 4, 0.5), "job", "rig");
  for (int k = 0; k <= 10; ++k) agg.add(at(1000.0 + 0.1 * k, 0.2 * k, 3.0, k < 5 ? 1U : 0U));
  const auto recs = agg.take();
  ASSERT_EQ(recs.size(), 1U);
  EXPECT_NEAR(recs[0].t_end_s - recs[0].t_start_s, 0.5, 1e-6);
  EXPECT_NEAR(recs[0].area_m2, 2.0 * 1.0, 1e-6);
}

TEST(IntervalAggregator, RateFollowsMeasuredPressureNotTarget) {
  IntervalAggregator agg(regular_boom(1, 4, 0.5, {1.2, 3.0}), "job", "rig");
  for (int k = 0; k <= 10; ++k) agg.add(at(1000.0 + 0.1 * k, 0.2 * k, 12.0, 1U));
  const auto recs = agg.take();
  ASSERT_EQ(recs.size(), 1U);
  EXPECT_NEAR(recs[0].applied_rate_lpha, 400.0, 1e-6);
  EXPECT_NEAR(recs[0].target_rate_lpha, 180.0, 1e-9);
}

TEST(IntervalAggregator, FlushClosesTheOpenInterval) {
  IntervalAggregator agg(regular_boom(1, 4, 0.5), "job", "rig");
  for (int k = 0; k <= 14; ++k) agg.add(at(1000.0 + 0.1 * k, 0.2 * k, 3.0, 1U));
  EXPECT_EQ(agg.take().size(), 1U);
  agg.flush();
  const auto last = agg.take();
  ASSERT_EQ(last.size(), 1U);
  EXPECT_NEAR(last[0].t_end_s, 1001.4, 1e-6);
}

TEST(IntervalAggregator, StraightStripsKeepOnlyTheirCorners) {
  IntervalAggregator agg(regular_boom(1, 4, 0.5), "job", "rig");
  for (int k = 0; k <= 10; ++k) agg.add(at(1000.0 + 0.1 * k, 0.2 * k, 3.0, 1U));
  const auto recs = agg.take();
  ASSERT_EQ(recs.size(), 1U);
  EXPECT_EQ(recs[0].ring.size(), 5U);  // four corners, closed
  EXPECT_NEAR(ring_area_m2(recs[0].ring), 4.0, 1e-9);
}

TEST(IntervalAggregator, CurvedStripsKeepTheirShape) {
  IntervalAggregator agg(regular_boom(1, 4, 0.5), "job", "rig");
  for (int k = 0; k <= 10; ++k) {
    AsAppliedSample s = at(1000.0 + 0.1 * k, 0.0, 3.0, 1U);
    const double a = 0.05 * k;  // a 4 m radius turn to the left
    s.x = 4.0 * std::sin(a);
    s.y = 4.0 - 4.0 * std::cos(a);
    s.heading_rad = a;
    agg.add(s);
  }
  const auto recs = agg.take();
  ASSERT_EQ(recs.size(), 1U);
  EXPECT_EQ(recs[0].ring.size(), 23U);  // every point of both edges
  // The arc's area between radii 3 and 5 over 0.5 rad: (25 - 9)/2 · 0.5 = 4 m² (chords: a bit less).
  EXPECT_NEAR(ring_area_m2(recs[0].ring), 4.0, 0.01);
}
