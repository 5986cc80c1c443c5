#include "spray/control/pid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

using namespace spray::control;

namespace {
constexpr double kDt = 0.01;

// First-order plant τ·ẏ + y = K·u (exact discretisation).
struct FirstOrderPlant {
  double k = 1.0, tau_s = 1.0, y = 0.0;
  double step(double u, double dt) {
    y += (1.0 - std::exp(-dt / tau_s)) * (k * u - y);
    return y;
  }
};

struct WindupRun {
  double max_abs_integral = 0.0;
  double recovery_s = 0.0;  // after the set point drops, time until y is within 5 % of it
};

// 10 s at an unreachable set point (plant max is 10), then a reachable one.
WindupRun windup_scenario(AntiWindup aw) {
  Pid pid({.kp = 2.0, .ti_s = 1.0, .u_min = 0.0, .u_max = 10.0, .anti_windup = aw});
  FirstOrderPlant plant;
  WindupRun run;
  double u = 0.0;
  for (int k = 0; k < 1000; ++k) {
    u = pid.step(15.0, plant.y, kDt);
    plant.step(u, kDt);
    run.max_abs_integral = std::fmax(run.max_abs_integral, std::fabs(pid.integral()));
  }
  for (int k = 0; k < 6000; ++k) {
    u = pid.step(5.0, plant.y, kDt);
    plant.step(u, kDt);
    if (std::fabs(plant.y - 5.0) > 0.25) run.recovery_s = (k + 1) * kDt;
  }
  return run;
}
}  // namespace

TEST(Pid, ProportionalAndIntegralFollowEquation2) {
  Pid pid({.kp = 2.0, .ti_s = 4.0, .u_min = -100, .u_max = 100, .anti_windup = AntiWindup::None});
  pid.reset(0.0);
  EXPECT_NEAR(pid.step(1.0, 0.0, 0.1), 0.0, 1e-12);  // bumpless first step: exactly u0
  // Then u = Kp·e + I with I growing by Kp/Ti·e·dt per step.
  const double u1 = pid.step(1.0, 0.0, 0.1);
  const double u2 = pid.step(1.0, 0.0, 0.1);
  EXPECT_NEAR(u2 - u1, 2.0 / 4.0 * 1.0 * 0.1, 1e-12);
}

TEST(Pid, AntiWindupStrategiesBoundTheIntegratorAndRecoverFaster) {
  const WindupRun none = windup_scenario(AntiWindup::None);
  const WindupRun ci = windup_scenario(AntiWindup::ConditionalIntegration);
  const WindupRun bc = windup_scenario(AntiWindup::BackCalculation);
  std::printf("  strategy      max|I|   recovery [s]\n  None         %7.2f   %6.2f\n"
              "  Conditional  %7.2f   %6.2f\n  BackCalc     %7.2f   %6.2f\n",
              none.max_abs_integral, none.recovery_s, ci.max_abs_integral, ci.recovery_s, bc.max_abs_integral,
              bc.recovery_s);
  EXPECT_GT(none.max_abs_integral, 50.0);  // winds up
  EXPECT_LE(ci.max_abs_integral, 20.0);    // ≤ u_max + |Kp|·max e
  EXPECT_LE(bc.max_abs_integral, 20.0);
  EXPECT_LT(ci.recovery_s, 0.5 * none.recovery_s);
  EXPECT_LT(bc.recovery_s, 0.5 * none.recovery_s);
}

TEST(Pid, BackCalculationTracksTheAppliedCommand) {
  // A downstream limiter holds the actuator at 3 while the PID would output more: with tracking
  // the integrator settles so that the unsaturated output stays near 3.
  Pid pid({.kp = 1.0, .ti_s = 1.0, .u_min = -10, .u_max = 10, .tracking_time_s = 0.1});
  pid.reset(0.0);
  for (int k = 0; k < 2000; ++k) pid.step(2.0, 0.0, kDt, 3.0);
  EXPECT_NEAR(pid.terms().unsaturated, 3.0, 0.3);
  EXPECT_LT(pid.integral(), 3.0);
}

TEST(Pid, NegativeGainRegulatesAReversePlant) {
  // Rig B-like static plant: opening the valve lowers the pressure, p = 15 − 0.1·aperture.
  Pid pid({.kp = -3.5, .ti_s = 1.2, .u_min = 0.0, .u_max = 100.0});
  pid.reset(20.0);
  double p = 15.0 - 0.1 * 20.0, u = 20.0;
  for (int k = 0; k < 3000; ++k) {
    u = pid.step(8.0, p, kDt);
    p += (1.0 - std::exp(-kDt / 1.1)) * ((15.0 - 0.1 * u) - p);
  }
  EXPECT_NEAR(p, 8.0, 0.01);
  EXPECT_NEAR(u, 70.0, 0.1);
}

TEST(Pid, ResetIsBumpless) {
  Pid pid({.kp = 4.0, .ti_s = 2.0, .td_s = 0.2});
  for (int k = 0; k < 100; ++k) pid.step(3.0, 2.0 + 0.01 * k, kDt);
  pid.reset(3.7);
  EXPECT_DOUBLE_EQ(pid.output(), 3.7);
  EXPECT_NEAR(pid.step(5.0, 1.0, kDt), 3.7, 1e-12);  // any error: same output
  pid.reset(99.0);
  EXPECT_NEAR(pid.step(5.0, 1.0, kDt), 12.0, 1e-12);  // clamped to u_max
}

TEST(Pid, RetuneKeepsOutputContinuousAndIntegrator) {
  Pid pid({.kp = 1.0, .ti_s = 1.0, .u_min = -100, .u_max = 100});
  pid.reset(0.0);
  for (int k = 0; k < 100; ++k) pid.step(1.0, 0.0, kDt);  // constant error e = 1
  const double u_before = pid.output();
  ASSERT_TRUE(pid.retune(3.0, 0.5, 0.0));                // without bumpless: +2 jump
  const double u_after = pid.step(1.0, 0.0, kDt);
  EXPECT_NEAR(u_after, u_before, 3.0 * kDt / 0.5 + 1e-9);  // only one integral increment
  // Changing Ti alone leaves the integrator as it is (001 Stage 4).
  const double i = pid.integral();
  ASSERT_TRUE(pid.retune(3.0, 7.0, 0.0));
  EXPECT_DOUBLE_EQ(pid.integral(), i);
  EXPECT_FALSE(pid.retune(std::nan(""), 1.0, 0.0));
  EXPECT_FALSE(pid.retune(1.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(pid.kp(), 3.0);
}

TEST(Pid, DerivativeActsOnMeasurementNotSetpoint) {
  Pid pid({.kp = 2.0, .ti_s = std::numeric_limits<double>::infinity(), .td_s = 0.5, .u_min = -100, .u_max = 100});
  pid.reset(0.0);
  pid.step(1.0, 1.0, kDt);
  const double u0 = pid.output();
  const double u1 = pid.step(2.0, 1.0, kDt);     // set-point step: proportional kick only
  EXPECT_NEAR(u1 - u0, 2.0 * 1.0, 1e-12);
  // Measurement ramp 1 bar/s: D → −Kp·Td·1 once the filter (Td/N = 0.05 s) has settled.
  double y = 1.0;
  for (int k = 0; k < 100; ++k) {
    y += 1.0 * kDt;
    pid.step(2.0, y, kDt);
  }
  EXPECT_NEAR(pid.terms().d, -2.0 * 0.5 * 1.0, 1e-3);
}

TEST(Pid, SetpointWeightRemovesProportionalKick) {
  Pid pid({.kp = 2.0, .ti_s = 1.0, .setpoint_weight = 0.0, .u_min = -100, .u_max = 100});
  pid.reset(0.0);
  pid.step(1.0, 1.0, kDt);
  const double u0 = pid.step(1.0, 1.0, kDt);
  const double u1 = pid.step(3.0, 1.0, kDt);
  EXPECT_NEAR(u1, u0, 1e-12);  // integral acts from the next step on
  EXPECT_GT(pid.step(3.0, 1.0, kDt), u1);
}

TEST(Pid, BadRuntimeInputHoldsOutput) {
  Pid pid({.kp = 1.0, .ti_s = 1.0});
  pid.reset(2.0);
  pid.step(1.0, 0.5, kDt);
  const double u = pid.output();
  EXPECT_DOUBLE_EQ(pid.step(std::nan(""), 0.5, kDt), u);
  EXPECT_DOUBLE_EQ(pid.step(1.0, std::numeric_limits<double>::infinity(), kDt), u);
  EXPECT_DOUBLE_EQ(pid.step(1.0, 0.5, 0.0), u);
}

TEST(Pid, InvalidParamsThrowNamingTheParameter) {
  try {
    Pid pid({.kp = 1.0, .ti_s = -1.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ti_s"), std::string::npos);
  }
  EXPECT_THROW(Pid({.u_min = 5, .u_max = 5}), std::invalid_argument);
  EXPECT_THROW(Pid({.kp = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(Pid({.setpoint_weight = 2.0}), std::invalid_argument);
}
