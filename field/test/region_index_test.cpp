#include "spray/field/region_index.hpp"

#include <gtest/gtest.h>

#include "spray/field/field_map.hpp"

using namespace spray::field;

namespace {
Polygon square(double x0, double y0, double s) { return {{{x0, y0}, {x0 + s, y0}, {x0 + s, y0 + s}, {x0, y0 + s}}, {}}; }
}  // namespace

TEST(Geometry, AreaAndContainsWithHole) {
  Polygon p = square(0, 0, 10);
  p.holes.push_back({{4, 4}, {6, 4}, {6, 6}, {4, 6}});
  EXPECT_DOUBLE_EQ(polygon_area_m2(p), 96.0);
  EXPECT_TRUE(contains(p, {1, 1}));
  EXPECT_FALSE(contains(p, {5, 5}));
  EXPECT_FALSE(contains(p, {11, 5}));
}

TEST(RegionIndex, LabelsMatchBruteForceOverAGrid) {
  // An L-shaped polygon with a hole, and a triangle beside it.
  Polygon l{{{0, 0}, {30, 0}, {30, 10}, {10, 10}, {10, 30}, {0, 30}}, {{{2, 2}, {5, 2}, {5, 5}, {2, 5}}}};
  Polygon t{{{35, 0}, {50, 0}, {35, 25}}, {}};
  RegionIndex idx({l, t}, {7, 9}, 3.0);
  int hits = 0;
  for (double y = -2.05; y < 33; y += 0.37)
    for (double x = -2.05; x < 52; x += 0.41) {
      const int expect = contains(l, {x, y}) ? 7 : contains(t, {x, y}) ? 9 : -1;
      ASSERT_EQ(idx.label_at({x, y}), expect) << x << "," << y;
      hits += expect >= 0;
    }
  EXPECT_GT(hits, 1000);
}

TEST(FieldMap, RateIsZeroOutsideInHolesAndInZeroZones) {
  Polygon field = square(0, 0, 100);
  field.holes.push_back({{50, 50}, {52, 50}, {52, 52}, {50, 52}});
  std::vector<Zone> zones{{square(0, 0, 50), 150.0, "a"}, {square(0, 90, 10), 0.0, "buffer"}};
  FieldMap m({field}, zones, 200.0);
  EXPECT_DOUBLE_EQ(m.rate_at({10, 10}), 150.0);
  EXPECT_DOUBLE_EQ(m.rate_at({70, 10}), 200.0);
  EXPECT_DOUBLE_EQ(m.rate_at({51, 51}), 0.0);
  EXPECT_DOUBLE_EQ(m.rate_at({5, 95}), 0.0);
  EXPECT_DOUBLE_EQ(m.rate_at({-1, 10}), 0.0);
  EXPECT_EQ(m.zone_at({5, 95}), 1);
  EXPECT_NEAR(m.area_m2(), 9996.0, 1e-9);
}
