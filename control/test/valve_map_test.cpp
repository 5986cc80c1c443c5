#include "spray/control/valve_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using spray::control::ValveMap;
using spray::control::ValveMapParams;
using spray::control::SectionBalance;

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

// rigs.md "Sections and the hydraulic balance": the same formulas as the simulated plant.
TEST(SectionBalance, ConvertsBetweenNozzleCountsAsThePumpBalanceSays) {
  const double k_n = 1.2 / std::sqrt(3e5);
  const SectionBalance b({.pump_flow_lpm = 40.0, .nominal_nozzles = 12, .k_n_lpm_per_sqrtpa = k_n});
  EXPECT_DOUBLE_EQ(b.nominal_pressure_bar(3.0, 12), 3.0);  // at n0 the map holds as it is
  // Fewer nozzles: the same angle gives more pressure, so p with 6 nozzles needs a lower p0.
  const double p0 = b.nominal_pressure_bar(3.0, 6);
  EXPECT_LT(p0, 3.0);
  EXPECT_NEAR(b.pressure_bar(p0, 6), 3.0, 1e-12);  // round trip
  // Against the balance written out: C_v from p0 at n0, then √p = Q/(C_v + n·K_n).
  const double c_v = 40.0 / std::sqrt(p0 * 1e5) - 12 * k_n;
  const double s = 40.0 / (c_v + 6 * k_n);
  EXPECT_NEAR(s * s / 1e5, 3.0, 1e-12);
  // Closed nozzles (n = 0) are a real state, unknown (< 0) is the nominal map, as is Q_p = 0.
  EXPECT_LT(b.nominal_pressure_bar(3.0, 0), p0);
  EXPECT_DOUBLE_EQ(b.nominal_pressure_bar(3.0, -1), 3.0);
  EXPECT_DOUBLE_EQ(SectionBalance(spray::control::SectionBalanceParams{}).nominal_pressure_bar(3.0, 6), 3.0);
  EXPECT_DOUBLE_EQ(b.nominal_pressure_bar(0.0, 6), 0.0);
  EXPECT_TRUE(std::isnan(b.nominal_pressure_bar(std::nan(""), 6)));
  // More nozzles than the pump can pressurise to p: unreachable → +inf (the map's x_max).
  EXPECT_TRUE(std::isinf(b.nominal_pressure_bar(50.0, 40)));
  EXPECT_THROW(SectionBalance({.pump_flow_lpm = -1.0}), std::invalid_argument);
  EXPECT_THROW(SectionBalance({.pump_flow_lpm = 40.0, .nominal_nozzles = 0}), std::invalid_argument);
}
