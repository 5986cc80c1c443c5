#include "spray/control/actuator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace spray::control;

namespace {
constexpr double kDt = 0.001;

MotorVoltageActuator rig_a() {
  return MotorVoltageActuator({.u_max_v = 12.0}, {.k_m_deg_per_vs = 1.71, .c0_v = 2.72,
                                                  .feedforward_voltage_v = 12.0});
}
}  // namespace

TEST(MotorVoltageActuator, ControlGoesThroughTheShaperAndIsWhatTheLawSeesApplied) {
  MotorVoltageActuator a({.u_max_v = 12.0, .dead_zone_compensation_v = 2.72},
                         {.k_m_deg_per_vs = 1.71, .c0_v = 2.72, .feedforward_voltage_v = 12.0});
  const ActuatorCommand c = a.drive({.mode = ActuatorMode::Control, .u = 1.0}, kDt);
  EXPECT_DOUBLE_EQ(c.voltage_v, 3.72);
  EXPECT_TRUE(c.enable);
  EXPECT_DOUBLE_EQ(a.applied(), 3.72);
  EXPECT_EQ(a.kind(), OutputKind::MotorVoltage);
}

TEST(MotorVoltageActuator, HoldStopsTheMotorAndReliefDrivesAtTheSupervisorsVoltage) {
  MotorVoltageActuator a = rig_a();
  ActuatorCommand c = a.drive({.mode = ActuatorMode::Relief, .relief_voltage_v = -6.0}, kDt);
  EXPECT_DOUBLE_EQ(c.voltage_v, -6.0);
  EXPECT_TRUE(c.enable);
  c = a.drive({.mode = ActuatorMode::Relief, .relief_voltage_v = -60.0}, kDt);
  EXPECT_DOUBLE_EQ(c.voltage_v, -12.0);  // never beyond the motor's limit
  c = a.drive({.mode = ActuatorMode::Hold}, kDt);
  EXPECT_DOUBLE_EQ(c.voltage_v, 0.0);
  EXPECT_FALSE(c.enable);
  EXPECT_DOUBLE_EQ(a.applied(), 0.0);
  c = a.drive({.mode = ActuatorMode::Rest}, kDt);  // resting under control: node stays enabled
  EXPECT_DOUBLE_EQ(c.voltage_v, 0.0);
  EXPECT_TRUE(c.enable);
}

TEST(MotorVoltageActuator, FeedforwardMovesExactlyToTheTargetAtFullSpeedThenStops) {
  MotorVoltageActuator a = rig_a();
  const double x0 = a.position_estimate();
  const double rate = a.feedforward_rate();
  EXPECT_NEAR(rate, 1.71 * (12.0 - 2.72), 1e-12);  // 15.9 °/s
  const double target = x0 - 1.8;                 // rigs.md: 12 -> 3 nozzles at 3 bar
  int driven = 0;
  for (int k = 0; k < 1000; ++k) {
    const ActuatorCommand c =
        a.drive({.mode = ActuatorMode::Feedforward, .position_target = target}, kDt);
    if (c.voltage_v != 0.0) ++driven;
    EXPECT_LE(c.voltage_v, 0.0);  // one direction, no reversal at the end
    EXPECT_GE(c.voltage_v, -12.0);
  }
  EXPECT_NEAR(a.position_estimate(), target, 1e-9);
  EXPECT_NEAR(driven * kDt, 1.8 / rate, 2e-3);  // 0.113 s of travel
}

TEST(MotorVoltageActuator, RefusesAFeedforwardVoltageInsideTheDeadZone) {
  EXPECT_THROW(MotorVoltageActuator({.u_max_v = 12.0},
                                    {.k_m_deg_per_vs = 1.71, .c0_v = 2.72, .feedforward_voltage_v = 2.0}),
               std::invalid_argument);
  EXPECT_THROW(MotorVoltageActuator({.u_max_v = 12.0},
                                    {.k_m_deg_per_vs = 0.0, .c0_v = 2.72, .feedforward_voltage_v = 12.0}),
               std::invalid_argument);
}

TEST(TimeProportioningActuator, FeedforwardAndControlBothAskTheShaperForAnAperture) {
  TimeProportioningActuator a({.initial_aperture_pct = 50.0});
  EXPECT_DOUBLE_EQ(a.applied(), 50.0);
  EXPECT_EQ(a.pressure_sign_of_positive_voltage(), -1);  // +V opens: the pressure falls
  for (int k = 0; k < 2000; ++k)
    a.drive({.mode = ActuatorMode::Feedforward, .position_target = 55.0}, kDt);
  EXPECT_NEAR(a.position_estimate(), 55.0, 1.0);  // within the 1 % resolution
  const ActuatorCommand c = a.drive({.mode = ActuatorMode::Control, .u = 40.0}, kDt);
  EXPECT_LT(c.voltage_v, 0.0);  // closing
  const ActuatorCommand h = a.drive({.mode = ActuatorMode::Hold}, kDt);
  EXPECT_FALSE(h.enable);
  EXPECT_DOUBLE_EQ(a.applied(), a.position_estimate());
}
