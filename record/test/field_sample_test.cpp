#include "spray/record/field_sample.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace spray::record;

TEST(FieldSample, BoomFromEdgesIsLeftPositiveFromTheBoomCentre) {
  // 3 sections of 1 m, edges from the antenna (+ right); the boom centre 0.5 m right of it.
  const auto b = boom_from_edges({-1.0, 0.0, 1.0, 2.0}, 0.5, {2, 3}, {1.2, 3.0});
  ASSERT_EQ(b.sections.size(), 3u);
  EXPECT_DOUBLE_EQ(b.sections[0].lateral_m, 1.0);   // the leftmost section is left of the centre
  EXPECT_DOUBLE_EQ(b.sections[1].lateral_m, 0.0);
  EXPECT_DOUBLE_EQ(b.sections[2].lateral_m, -1.0);
  EXPECT_DOUBLE_EQ(b.sections[0].width_m, 1.0);
  EXPECT_EQ(b.sections[0].nozzles, 2);
  EXPECT_EQ(b.sections[1].nozzles, 3);
  EXPECT_EQ(b.sections[2].nozzles, 1);  // left out of the list
  EXPECT_DOUBLE_EQ(b.nozzle.q_ref_lpm, 1.2);
}

TEST(FieldSample, MeasuredSampleTurnsTheGridHeadingIntoTheMathConvention) {
  MeasuredFix m;
  m.t_s = 1.7e9;
  m.boom_centre = {500000.0, 5400000.0};
  m.heading_cw_rad = std::numbers::pi / 2.0;  // due east
  m.speed_mps = 2.5;
  m.pressure_bar = 2.9;
  m.target_rate_lpha = 150.0;
  m.fix_quality = 5;
  m.section_feedback = 0b1011;
  const auto s = measured_sample(m);
  EXPECT_NEAR(s.heading_rad, 0.0, 1e-12);  // +x
  EXPECT_DOUBLE_EQ(s.x, 500000.0);
  EXPECT_DOUBLE_EQ(s.y, 5400000.0);
  EXPECT_DOUBLE_EQ(s.pressure_bar, 2.9);
  EXPECT_DOUBLE_EQ(s.speed_mps, 2.5);
  EXPECT_EQ(s.fix_quality, 5);
  EXPECT_EQ(s.section_open, 0b1011u);
  m.heading_cw_rad = 0.0;  // north
  EXPECT_NEAR(measured_sample(m).heading_rad, std::numbers::pi / 2.0, 1e-12);
}

TEST(FieldSample, CellRowsCoverASquareWithAHoleOnce) {
  // 10 m square with a 2 m hole, at an origin offset; cells of 0.5 m.
  Polygon p;
  const Point o{1000.0, 2000.0};
  p.outer = {{1000, 2000}, {1010, 2000}, {1010, 2010}, {1000, 2010}, {1000, 2000}};
  p.holes = {{{1004, 2004}, {1004, 2006}, {1006, 2006}, {1006, 2004}, {1004, 2004}}};
  const auto rows = cell_rows({p}, o, 0.5);
  double area = 0.0;
  int split = 0;
  for (const auto& r : rows) {
    EXPECT_GE(r.x1, r.x0);
    EXPECT_GT(r.y, 0.0);
    EXPECT_LT(r.y, 10.0);
    area += (r.x1 - r.x0) * 0.5;
    if (r.y > 4.0 && r.y < 6.0) ++split;
  }
  EXPECT_EQ(rows.size(), 20u + 4u);  // 20 rows, the 4 through the hole in two spans
  EXPECT_EQ(split, 8);
  EXPECT_NEAR(area, 100.0 - 4.0, 1e-9);
}
