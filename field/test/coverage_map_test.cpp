#include "spray/field/coverage_map.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "spray/field/boom_footprint.hpp"
#include "spray/field/section_planner.hpp"

using namespace spray::field;

TEST(CoverageMap, QuadPaintsItsAreaOnce) {
  CoverageMap m(0.1);
  const std::size_t n = m.paint_quad({0, 0}, {3, 0}, {0, 2}, {3, 2});
  EXPECT_EQ(n, 600u);  // 3 m × 2 m at 10 cm
  EXPECT_EQ(m.count_at({1.5, 1.0}), 1);
  EXPECT_EQ(m.count_at({3.05, 1.0}), 0);
}

TEST(CoverageMap, SharedEdgesDoNotDoublePaint) {
  // A straight pass cut into many steps, 4 adjacent sections, oblique heading so edges fall
  // through cell centres at odd places: nothing is painted twice.
  CoverageMap m(0.1);
  BoomFootprint boom(BoomGeometry{{1.3, 1.7, 2.0, 0.9}, 1.0, 0.0});
  const double h = 0.37;
  Vec2 prev{0, 0};
  for (int k = 1; k <= 200; ++k) {
    const Vec2 p = (0.0731 * k) * heading_vector(h);
    paint_coverage(m, boom, prev, h, p, h, 0xF);
    prev = p;
  }
  int twice = 0, once = 0;
  m.for_each_painted([&](Vec2, int c) { (c > 1 ? twice : once)++; });
  EXPECT_EQ(twice, 0);
  EXPECT_NEAR(once * 0.01, 5.9 * 0.0731 * 200, 0.5);  // width × length
}

TEST(CoverageMap, OverlappingPassesCountTwiceAndCoveredFraction) {
  CoverageMap m(0.1);
  m.paint_quad({0, 0}, {4, 0}, {0, 10}, {4, 10});
  m.paint_quad({3, 0}, {7, 0}, {3, 10}, {7, 10});
  EXPECT_EQ(m.count_at({3.5, 5}), 2);
  EXPECT_EQ(m.count_at({5.5, 5}), 1);
  EXPECT_NEAR(m.covered_fraction({6, 5}, {8, 5}), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(m.covered_fraction({8, 5}, {9, 5}), 0.0);
}

TEST(CoverageMap, NegativeCoordinatesAndSparseTiles) {
  CoverageMap m(0.1);
  m.paint_quad({-1000, -1000}, {-999, -1000}, {-1000, -999}, {-999, -999});
  m.paint_quad({1000, 1000}, {1001, 1000}, {1000, 1001}, {1001, 1001});
  EXPECT_EQ(m.count_at({-999.5, -999.5}), 1);
  EXPECT_EQ(m.count_at({1000.5, 1000.5}), 1);
  EXPECT_LE(m.tiles(), 8u);  // two 1 m² squares, not the 2 km box between them
  EXPECT_LT(m.memory_bytes(), 64u * 1024u);
}

TEST(CoverageMap, CountSaturatesAtThree) {
  CoverageMap m(0.1);
  for (int k = 0; k < 5; ++k) m.paint_quad({0, 0}, {1, 0}, {0, 1}, {1, 1});
  EXPECT_EQ(m.count_at({0.5, 0.5}), 3);
}
