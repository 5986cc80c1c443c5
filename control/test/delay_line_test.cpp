#include "spray/control/delay_line.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using spray::control::DelayLine;

TEST(DelayLine, CapacityCoversHmax) {
  const DelayLine d(1e-3, 0.2);
  EXPECT_GE(d.capacity(), 202u);
  EXPECT_LE(d.capacity(), 203u);
}

TEST(DelayLine, ResetFillsHistory) {
  DelayLine d(1e-3, 0.2);
  d.reset(3.5);
  EXPECT_DOUBLE_EQ(d.at(0.0), 3.5);
  EXPECT_DOUBLE_EQ(d.at(0.2), 3.5);
}

TEST(DelayLine, ReadsExactSamplesAndInterpolates) {
  DelayLine d(1e-3, 0.2);
  d.reset(0.0);
  for (int k = 1; k <= 1000; ++k) d.push(static_cast<double>(k));  // ramp: x(t) = k
  EXPECT_DOUBLE_EQ(d.at(0.0), 1000.0);
  EXPECT_NEAR(d.at(0.1), 900.0, 1e-9);
  EXPECT_NEAR(d.at(0.2), 800.0, 1e-9);
  EXPECT_NEAR(d.at(0.1505), 849.5, 1e-9);  // between samples: linear
}

TEST(DelayLine, ClampsHToRange) {
  DelayLine d(1e-3, 0.1);
  d.reset(0.0);
  for (int k = 1; k <= 500; ++k) d.push(static_cast<double>(k));
  EXPECT_NEAR(d.at(0.5), d.at(0.1), 1e-12);
  EXPECT_DOUBLE_EQ(d.at(-1.0), 500.0);
}

TEST(DelayLine, WrapsAroundManyTimes) {
  DelayLine d(1e-3, 0.01);
  d.reset(0.0);
  for (int k = 1; k <= 100000; ++k) d.push(static_cast<double>(k));
  EXPECT_NEAR(d.at(0.01), 99990.0, 1e-9);
  EXPECT_NEAR(d.at(0.0025), 99997.5, 1e-9);
}

TEST(DelayLine, RejectsBadConfiguration) {
  EXPECT_THROW(DelayLine(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(DelayLine(1e-3, -0.1), std::invalid_argument);
}
