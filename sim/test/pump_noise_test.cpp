#include "spray/sim/pump_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace spray::sim {
namespace {

TEST(PumpNoise, PulsationIsPeriodicWithTheGivenAmplitude) {
  PumpNoise n({{{0.3, 23.0}}, 0.0}, 1);
  double peak = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 1e-4;
    peak = std::max(peak, std::abs(n.pulsation_bar(t)));
    EXPECT_NEAR(n.pulsation_bar(t), n.pulsation_bar(t + 1.0 / 23.0), 1e-9);
    EXPECT_DOUBLE_EQ(n.sample(t), n.pulsation_bar(t));  // no white noise configured
  }
  EXPECT_NEAR(peak, 0.3, 1e-3);
}

TEST(PumpNoise, WhiteNoiseHasTheGivenSigmaAndIsSeeded) {
  PumpNoise a({{}, 0.05}, 3), b({{}, 0.05}, 3);
  double sq = 0.0;
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const double v = a.sample(0.0);
    ASSERT_EQ(v, b.sample(0.0));
    sq += v * v;
  }
  EXPECT_NEAR(std::sqrt(sq / n), 0.05, 0.002);
}

TEST(PumpNoise, RejectsBadParams) {
  EXPECT_THROW(PumpNoise({{{-0.1, 23.0}}, 0.0}, 1), std::invalid_argument);
  EXPECT_THROW(PumpNoise({{{0.1, NAN}}, 0.0}, 1), std::invalid_argument);
  EXPECT_THROW(PumpNoise({{}, -1.0}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
