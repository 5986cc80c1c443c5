#include "spray/control/setpoint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace spray::control;

namespace {
SetpointCalculator rig_a() { return SetpointCalculator(SetpointParams{}); }  // ISO 03, 0.5 m, 1–6 bar
}  // namespace

TEST(Setpoint, RigsMdExampleNumbers) {
  const auto calc = rig_a();
  const auto r2 = calc.compute(200.0, 2.0);
  EXPECT_NEAR(r2.nozzle_flow_lpm, 1.2, 1e-12);
  EXPECT_NEAR(r2.p_set_bar, 3.0, 1e-12);
  EXPECT_EQ(r2.status, SetpointStatus::Ok);

  const auto r28 = calc.compute(200.0, 2.8);
  EXPECT_NEAR(r28.p_set_bar, 5.9, 0.05);
  EXPECT_TRUE(r28.rate_held());

  const auto r12 = calc.compute(200.0, 1.2);
  EXPECT_NEAR(r12.p_set_bar, 1.1, 0.05);
  EXPECT_TRUE(r12.rate_held());

  const auto r1 = calc.compute(200.0, 1.0);
  EXPECT_NEAR(r1.p_raw_bar, 0.75, 1e-12);
  EXPECT_DOUBLE_EQ(r1.p_set_bar, 1.0);  // clamped to the window
  EXPECT_EQ(r1.status, SetpointStatus::BelowWindow);
  EXPECT_FALSE(r1.rate_held());
}

TEST(Setpoint, AboveWindowClampsDown) {
  const auto r = rig_a().compute(200.0, 3.5);  // 7.7 bar needed
  EXPECT_GT(r.p_raw_bar, 6.0);
  EXPECT_DOUBLE_EQ(r.p_set_bar, 6.0);
  EXPECT_EQ(r.status, SetpointStatus::AboveWindow);
}

TEST(Setpoint, NoSpeedAndBadRateAreSafe) {
  const auto calc = rig_a();
  for (double v : {0.0, 0.05, -1.0, std::nan("")}) {
    const auto r = calc.compute(200.0, v);
    EXPECT_EQ(r.status, SetpointStatus::NoSpeed) << v;
    EXPECT_DOUBLE_EQ(r.p_set_bar, 1.0);
  }
  EXPECT_EQ(calc.compute(std::nan(""), 2.0).status, SetpointStatus::InvalidRate);
  EXPECT_EQ(calc.compute(-5.0, 2.0).status, SetpointStatus::InvalidRate);
}

TEST(Setpoint, AppliedRateIsTheInverse) {
  const auto calc = rig_a();
  EXPECT_NEAR(calc.applied_rate_lpha(3.0, 2.0), 200.0, 1e-9);
  const auto r = calc.compute(150.0, 2.3);
  EXPECT_NEAR(calc.applied_rate_lpha(r.p_set_bar, 2.3), 150.0, 1e-9);
  // Clamped: at 1 m/s the minimum pressure over-applies.
  EXPECT_GT(calc.applied_rate_lpha(calc.compute(200.0, 1.0).p_set_bar, 1.0), 200.0);
  EXPECT_EQ(calc.applied_rate_lpha(3.0, 0.0), 0.0);
}

TEST(Setpoint, InvalidParamsThrow) {
  auto bad = [](auto mutate) {
    SetpointParams p;
    mutate(p);
    return p;
  };
  EXPECT_THROW(SetpointCalculator(bad([](SetpointParams& p) { p.nozzle_size = "x"; })), std::invalid_argument);
  EXPECT_THROW(SetpointCalculator(bad([](SetpointParams& p) { p.spacing_m = 0.0; })), std::invalid_argument);
  EXPECT_THROW(SetpointCalculator(bad([](SetpointParams& p) { p.p_max_bar = 0.5; })), std::invalid_argument);
  EXPECT_THROW(SetpointCalculator(bad([](SetpointParams& p) { p.p_min_bar = -1.0; })), std::invalid_argument);
}
