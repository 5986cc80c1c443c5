#include "spray/field/shared_coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace spray::field;

namespace {
Polygon rect(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}}; }

// Heading north along x = x0 from y0 to y1 at v, or south (from y1 to y0) when `south`.
std::vector<TrackSample> pass(double x0, double y0, double y1, double v, bool south, double t0 = 0.0) {
  std::vector<TrackSample> s;
  const double len = y1 - y0;
  for (double t = 0; t * v <= len + 1e-9; t += 0.1) {
    const double d = t * v;
    s.push_back({t0 + t, {x0, south ? y1 - d : y0 + d}, south ? M_PI : 0.0});
  }
  return s;
}
}  // namespace

TEST(SharedCoverage, OpenRunsMergeAdjacentOpenSectionsIntoOneQuad) {
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});
  std::vector<SwathQuad> q;
  open_runs(boom, {0, 0}, 0.0, {0, 1}, 0.0, 0b1011, q);  // sections 1, 2 and 4
  ASSERT_EQ(q.size(), 2u);
  EXPECT_NEAR(norm(q[0].r0 - q[0].l0), 6.0, 1e-9);  // 1 + 2
  EXPECT_NEAR(norm(q[1].r0 - q[1].l0), 3.0, 1e-9);
  EXPECT_NEAR(q[0].l1.y - q[0].l0.y, 1.0, 1e-9);
  q.clear();
  open_runs(boom, {0, 0}, 0.0, {0, 50}, 0.0, 0xF, q);  // a fix gap paints nothing
  EXPECT_TRUE(q.empty());
}

TEST(SharedCoverage, PeerCoverageDropsItsOwnEchoAndOtherJobsAndPaintsAfterTheDelay) {
  PeerCoverage peers("rig-a", "job-1", 0.1);
  CoverageSegment s{"rig-a", "job-1", 1.0, false, {{{0, 0}, {3, 0}, {0, 1}, {3, 1}}}};
  EXPECT_FALSE(peers.accept(s));  // our own echo
  s.rig_id = "rig-b";
  s.job_id = "job-2";
  EXPECT_FALSE(peers.accept(s));  // another job
  EXPECT_EQ(peers.peers(), 0u);
  s.job_id = "job-1";
  EXPECT_TRUE(peers.accept(s));
  EXPECT_EQ(peers.slowest_peer_s(), 1.0);
  CoverageMap map;
  EXPECT_EQ(peers.paint_until(1.05, map), 0u);  // not yet: 1.0 + 0.1 delay
  EXPECT_EQ(map.count_at({1.5, 0.5}), 0);
  EXPECT_EQ(peers.paint_until(1.1, map), 1u);
  EXPECT_EQ(map.count_at({1.5, 0.5}), 1);
  EXPECT_EQ(peers.paint_until(5.0, map), 0u);  // painted once
  s.finished = true;
  s.quads.clear();
  peers.accept(s);
  EXPECT_TRUE(std::isinf(peers.slowest_peer_s()));
}

TEST(SharedCoverage, TwoRigFloorIsWhatTheSectionWidthForcesTwice) {
  FieldMap map({rect(-0.5, 0, 24.5, 100)}, {}, 200.0);  // edges off the boundary
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});  // 12 m
  // a drives x = 6 north, b drives x = 18 south at the same time: disjoint, nothing twice.
  TwoRigFloor f = two_rig_floor(map, boom, {}, pass(6, -5, 105, 2.5, false), pass(18, -5, 105, 2.5, true));
  EXPECT_NEAR(f.both_m2, 0.0, 1.0);
  EXPECT_NEAR(f.a_m2, 1200.0, 15.0);
  EXPECT_NEAR(f.b_m2, 1200.0, 15.0);
  // b drives x = 13.5 later, over [7.5, 19.5]: its section [7.5, 10.5] is covered and
  // [10.5, 13.5] half covered (threshold 0.5: off), so b sprays nothing a sprayed.
  f = two_rig_floor(map, boom, {}, pass(6, -5, 105, 2.5, false), pass(13.5, -5, 105, 2.5, true, 60.0));
  EXPECT_LT(f.both_m2, 15.0);
  // At x = 17 its section [11, 14] is a third covered: it opens and sprays [11, 12] twice.
  f = two_rig_floor(map, boom, {}, pass(6, -5, 105, 2.5, false), pass(17, -5, 105, 2.5, true, 60.0));
  EXPECT_NEAR(f.both_m2, 100.0, 15.0);
}
