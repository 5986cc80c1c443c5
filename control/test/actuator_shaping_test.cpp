#include "spray/control/actuator_shaping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

using namespace spray::control;

namespace {
constexpr double kDt = 0.001;  // 1 kHz loop

// Runs the shaper for n cycles at a constant desired aperture; returns the number of driven cycles.
int drive_cycles(TimeProportioningShaper& s, double desired, int n) {
  int driven = 0;
  for (int k = 0; k < n; ++k) driven += s.shape(desired, kDt).voltage_v != 0.0 ? 1 : 0;
  return driven;
}
}  // namespace

TEST(MotorVoltageShaper, SaturatesAndCompensatesTheDeadZone) {
  MotorVoltageShaper s({.u_max_v = 12.0, .dead_zone_compensation_v = 2.72});
  EXPECT_DOUBLE_EQ(s.shape(1.0, kDt), 3.72);
  EXPECT_DOUBLE_EQ(s.shape(-1.0, kDt), -3.72);
  EXPECT_DOUBLE_EQ(s.shape(0.01, kDt), 0.0);  // below epsilon: a stop, not a nudge
  EXPECT_DOUBLE_EQ(s.shape(11.0, kDt), 12.0);
  EXPECT_DOUBLE_EQ(s.shape(-40.0, kDt), -12.0);
}

TEST(MotorVoltageShaper, SlewLimitAndSafeNaN) {
  MotorVoltageShaper s({.u_max_v = 12.0, .slew_limit_v_per_s = 100.0});  // 0.1 V per ms
  EXPECT_NEAR(s.shape(12.0, kDt), 0.1, 1e-12);
  EXPECT_NEAR(s.shape(12.0, kDt), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(s.shape(std::nan(""), kDt), 0.0);  // stop at once, not slewed
  EXPECT_NEAR(s.shape(-12.0, kDt), -0.1, 1e-12);
  EXPECT_THROW(MotorVoltageShaper({.u_max_v = 0.0}), std::invalid_argument);
  EXPECT_THROW(MotorVoltageShaper({.u_max_v = 12.0, .dead_zone_compensation_v = 13.0}), std::invalid_argument);
}

TEST(TimeProportioningShaper, NoMoveBelowTheResolution) {
  TimeProportioningShaper s({.initial_aperture_pct = 40.0});
  EXPECT_EQ(drive_cycles(s, 40.6, 1000), 0);
  EXPECT_DOUBLE_EQ(s.aperture_estimate_pct(), 40.0);
}

TEST(TimeProportioningShaper, OnePercentIsOneMinimumPulse) {
  TimeProportioningShaper s({.initial_aperture_pct = 40.0});
  EXPECT_EQ(drive_cycles(s, 41.5, 1000), 200);  // 0.2 s at +V, then hold: 1.5 % rounds to 1 %
  EXPECT_NEAR(s.aperture_estimate_pct(), 41.0, 1e-9);
  const auto out = s.shape(41.5, kDt);
  EXPECT_EQ(out.voltage_v, 0.0);
  EXPECT_EQ(out.direction, 0);
}

TEST(TimeProportioningShaper, LongMoveIsWholeQuantaAtTheSlewRate) {
  TimeProportioningShaper s({.initial_aperture_pct = 20.0});
  const int driven = drive_cycles(s, 30.0, 5000);
  EXPECT_EQ(driven, 2000);  // 10 % at 5 %/s
  EXPECT_NEAR(s.aperture_estimate_pct(), 30.0, 1e-9);
  EXPECT_EQ(drive_cycles(s, 25.0, 5000), 1000);  // closing back
  EXPECT_LT(s.shape(25.0, kDt).voltage_v, 1.0);
  EXPECT_NEAR(s.aperture_estimate_pct(), 25.0, 1e-9);
}

TEST(TimeProportioningShaper, PulsesNeverShorterThanTheMinimum) {
  TimeProportioningShaper s({.initial_aperture_pct = 50.0});
  std::vector<int> pulse_lengths;
  double v_prev = 0.0;
  int run = 0;
  for (int k = 0; k < 20000; ++k) {
    // A desired aperture that wanders and reverses often (a PI output on a noisy signal).
    const double desired = 50.0 + 3.0 * std::sin(k * 0.003) + 1.2 * std::sin(k * 0.037);
    const double v = s.shape(desired, kDt).voltage_v;
    if (v != v_prev && v_prev != 0.0) {
      pulse_lengths.push_back(run);
      run = 0;
    }
    run = v != 0.0 ? (v == v_prev ? run + 1 : 1) : 0;
    v_prev = v;
  }
  ASSERT_GT(pulse_lengths.size(), 5u);
  for (int len : pulse_lengths) {
    EXPECT_GE(len, 200);
    EXPECT_EQ(len % 200, 0) << len;  // quantised to the minimum pulse
  }
}

TEST(TimeProportioningShaper, MidPulseReversalWaitsForTheQuantum) {
  TimeProportioningShaper s({.initial_aperture_pct = 50.0});
  for (int k = 0; k < 50; ++k) EXPECT_GT(s.shape(60.0, kDt).voltage_v, 0.0);
  for (int k = 0; k < 150; ++k) EXPECT_GT(s.shape(40.0, kDt).voltage_v, 0.0);  // quantum completes
  EXPECT_LT(s.shape(40.0, kDt).voltage_v, 0.0);                              // then reverses
}

TEST(TimeProportioningShaper, ClampsAndHoldsOnBadInput) {
  TimeProportioningShaper s({.initial_aperture_pct = 98.0});
  drive_cycles(s, 150.0, 3000);
  EXPECT_NEAR(s.aperture_estimate_pct(), 100.0, 1e-9);
  EXPECT_EQ(s.shape(150.0, kDt).voltage_v, 0.0);
  EXPECT_EQ(drive_cycles(s, std::nan(""), 500), 0);
  s.reset(-20.0);
  EXPECT_DOUBLE_EQ(s.aperture_estimate_pct(), 0.0);
  EXPECT_THROW(TimeProportioningShaper({.min_pulse_s = 0.0}), std::invalid_argument);
}

TEST(TimeProportioningShaper, AppliedIsTheEstimateWhileMovingAndTheRequestWhileHolding) {
  TimeProportioningShaper s({.initial_aperture_pct = 50.0});
  // Inside the 1 % resolution the valve holds; the request counts as realised, so a tracking
  // integrator is not pulled back to 50 % and can still accumulate the last step.
  TimeProportioningOutput out = s.shape(50.6, kDt);
  EXPECT_EQ(out.direction, 0);
  EXPECT_DOUBLE_EQ(out.applied_pct, 50.6);
  // While moving, only what the valve has travelled so far (the slew the law must see).
  out = s.shape(60.0, kDt);
  EXPECT_EQ(out.direction, 1);
  EXPECT_DOUBLE_EQ(out.applied_pct, out.aperture_estimate_pct);
  EXPECT_LT(out.applied_pct, 50.1);
  // Non-finite request: holds, and reports the estimate.
  for (int k = 0; k < 400; ++k) out = s.shape(std::nan(""), kDt);
  EXPECT_EQ(out.direction, 0);
  EXPECT_DOUBLE_EQ(out.applied_pct, out.aperture_estimate_pct);
}
