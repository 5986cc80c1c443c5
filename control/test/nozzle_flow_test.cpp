#include "spray/control/nozzle_flow.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace spray::control;

TEST(NozzleFlow, IsoSizesAtThreeBar) {
  EXPECT_DOUBLE_EQ(iso10625_reference_flow_lpm("01"), 0.4);
  EXPECT_DOUBLE_EQ(iso10625_reference_flow_lpm("015"), 0.6);
  EXPECT_DOUBLE_EQ(iso10625_reference_flow_lpm("025"), 1.0);
  EXPECT_DOUBLE_EQ(iso10625_reference_flow_lpm("03"), 1.2);
  EXPECT_DOUBLE_EQ(iso10625_reference_flow_lpm("08"), 3.2);
}

TEST(NozzleFlow, UnknownSizeThrowsNamingIt) {
  try {
    (void)iso10625_reference_flow_lpm("07");
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'07'"), std::string::npos) << e.what();
  }
}

TEST(NozzleFlow, OrificeLawAndInverse) {
  const NozzleModel n = make_nozzle_model("03");
  EXPECT_DOUBLE_EQ(n.flow_lpm(3.0), 1.2);
  EXPECT_NEAR(n.flow_lpm(12.0), 2.4, 1e-12);  // 4× pressure → 2× flow
  EXPECT_NEAR(n.pressure_bar(n.flow_lpm(4.7)), 4.7, 1e-12);
  EXPECT_EQ(n.flow_lpm(-1.0), 0.0);
  EXPECT_EQ(n.flow_lpm(std::nan("")), 0.0);
  EXPECT_EQ(n.pressure_bar(-1.0), 0.0);
}

TEST(NozzleFlow, RateEquation000) {
  // rigs.md example: 1.2 L/min per nozzle at 0.5 m and 2 m/s is 200 L/ha.
  EXPECT_NEAR(rate_lpha_from_flow(1.2, 2.0, 0.5), 200.0, 1e-9);
  EXPECT_NEAR(flow_lpm_for_rate(200.0, 2.0, 0.5), 1.2, 1e-12);
  // n nozzles over a crop-line distance S: 3 nozzles over 1.5 m is the same as 1 per 0.5 m.
  EXPECT_NEAR(rate_lpha_from_flow(1.2, 2.0, 1.5, 3), 200.0, 1e-9);
  EXPECT_EQ(rate_lpha_from_flow(1.2, 0.0, 0.5), 0.0);
}

TEST(NozzleFlow, Equation001AgreesWith000) {
  // 001 eq. (1) in km/h and cm, n nozzles, total flow.
  for (double v_mps : {1.0, 2.0, 2.8}) {
    for (int n : {1, 12}) {
      const double q_000_total = flow_lpm_for_rate(200.0, v_mps, 0.5) * n;
      const double q_001 = boom_flow_lpm_001(200.0, v_mps * 3.6, n, 50.0);
      EXPECT_NEAR(q_001, q_000_total, 1e-12) << v_mps << " m/s, " << n << " nozzles";
    }
  }
  EXPECT_NEAR(boom_flow_lpm_001(200.0, 7.2, 1, 50.0), 1.2, 1e-12);
}
