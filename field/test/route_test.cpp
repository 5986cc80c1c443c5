#include "spray/field/route.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace spray::field;

TEST(Route, PoseAlongLegsAndProfile) {
  Route r({{{{0, 0}, {0, 100}}, 2.0}, {{{0, 100}, {50, 100}}, 2.8}});
  EXPECT_DOUBLE_EQ(r.length_m(), 150.0);
  RoutePose p = r.at(50);
  EXPECT_NEAR(p.position.y, 50, 1e-12);
  EXPECT_NEAR(p.heading_rad, 0.0, 1e-12);
  EXPECT_EQ(p.leg, 0);
  p = r.at(125);
  EXPECT_NEAR(p.position.x, 25, 1e-12);
  EXPECT_NEAR(p.heading_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_DOUBLE_EQ(p.leg_speed_mps, 2.8);
  EXPECT_TRUE(r.at(151).finished);
  double t_end = 0;
  const auto prof = r.speed_profile(0.5, t_end);
  // 100 m at 2 m/s + 50 m at 2.8 m/s, the stop ramp centred on the end.
  EXPECT_NEAR(t_end, 50 + 50 / 2.8 + 0.5 * 2.8 / 0.5, 1e-9);
  // Integrating the profile gives the route's length (ramps centred on the boundaries).
  double s = 0;
  for (std::size_t i = 1; i < prof.size(); ++i) s += 0.5 * (prof[i].speed_mps + prof[i - 1].speed_mps) * (prof[i].t_s - prof[i - 1].t_s);
  EXPECT_NEAR(s, 150.0, 1e-6);
}
