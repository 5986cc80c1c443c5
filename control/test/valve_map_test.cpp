#include "spray/control/valve_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using spray::control::ValveMap;
using spray::control::ValveMapParams;

TEST(ValveMap, MatchesRigANumbers) {
  const ValveMap map;
  // rigs.md: 0 bar at x ≈ 65.4°, 7 bar at x ≈ 78.2°.
  EXPECT_NEAR(map.x_zero_deg(), 65.4, 0.05);
  EXPECT_NEAR(map.angle_deg(7.0), 78.2, 0.05);
  EXPECT_NEAR(map.pressure_bar(78.2), 7.0, 0.02);
  EXPECT_DOUBLE_EQ(map.pressure_bar(map.x_zero_deg()), 0.0);
}

TEST(ValveMap, InverseRoundTripsOverWorkingRange) {
  const ValveMap map;
  for (double p = 0.05; p <= 7.0; p += 0.05) {
    EXPECT_NEAR(map.pressure_bar(map.angle_deg(p)), p, 1e-9) << "p = " << p;
  }
}

TEST(ValveMap, IsMonotonicIncreasing) {
  const ValveMap map;
  double prev = -1.0;
  for (double x = 60.0; x <= 90.0; x += 0.1) {
    const double p = map.pressure_bar(x);
    EXPECT_GE(p, prev);
    prev = p;
  }
}

TEST(ValveMap, EdgesAreDefined) {
  const ValveMap map;
  EXPECT_DOUBLE_EQ(map.angle_deg(0.0), map.x_zero_deg());
  EXPECT_DOUBLE_EQ(map.angle_deg(-3.0), map.x_zero_deg());
  EXPECT_DOUBLE_EQ(map.pressure_bar(10.0), 0.0);   // far open: no negative pressure
  EXPECT_DOUBLE_EQ(map.pressure_bar(54.0), 0.0);   // near the pole −γ: still 0, not a blow-up
  EXPECT_DOUBLE_EQ(map.angle_deg(1e3), map.x_max_deg());  // past the asymptote α²
  EXPECT_DOUBLE_EQ(map.pressure_bar(120.0), map.p_max_bar());
  EXPECT_TRUE(std::isnan(map.angle_deg(std::nan(""))));
  EXPECT_TRUE(std::isnan(map.pressure_bar(std::nan(""))));
}

TEST(ValveMap, RejectsNonMonotonicParameters) {
  ValveMapParams p;
  p.alpha_sqrtpa_per_deg = -1.0;
  EXPECT_THROW(ValveMap{p}, std::invalid_argument);
  p = {};
  p.beta_sqrtpa = 0.0;  // αγ − β < 0
  EXPECT_THROW(ValveMap{p}, std::invalid_argument);
  p = {};
  p.x_max_deg = 60.0;  // below the zero-pressure angle
  EXPECT_THROW(ValveMap{p}, std::invalid_argument);
}
