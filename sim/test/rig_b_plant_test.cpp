#include "spray/sim/rig_b_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;

RigBParams quiet_params() {
  RigBParams p;
  p.noise = {};
  return p;
}

void run(RigBPlant& plant, double u_v, double duration_s) {
  const int n = static_cast<int>(std::lround(duration_s / kDt));
  for (int i = 0; i < n; ++i) plant.step(u_v, kDt);
}

TEST(RigBValveMap, InterpolatesTable2AndFillsMissingRows) {
  const RigBValveMap m{RigBParams{}};
  EXPECT_DOUBLE_EQ(m.opening_bar(50.0), 10.499);
  EXPECT_DOUBLE_EQ(m.closing_bar(50.0), 9.901);
  EXPECT_NEAR(m.opening_bar(45.0), 0.5 * (12.94 + 10.499), 1e-12);
  EXPECT_DOUBLE_EQ(m.opening_bar(0.0), 15.5);  // below 10 %: the 10 % row holds
  EXPECT_DOUBLE_EQ(m.closing_bar(100.0), 6.1);
  // "—" rows (80–100 %) take their only neighbour's (70 %) dynamics
  EXPECT_DOUBLE_EQ(m.delay_s(90.0, true), 0.5);
  EXPECT_DOUBLE_EQ(m.tau_s(90.0, true), 2.0);
  EXPECT_DOUBLE_EQ(m.delay_s(95.0, false), 0.7);
  EXPECT_DOUBLE_EQ(m.tau_s(85.0, false), 2.1);
  // Interpolated between rows, on the branch asked for
  EXPECT_NEAR(m.delay_s(15.0, true), 0.8, 1e-12);
  EXPECT_NEAR(m.tau_s(35.0, false), 0.5 * (2.25 + 1.8), 1e-12);
}

TEST(RigBValveMap, PlayOperatorHoldsOnReversal) {
  const RigBValveMap m{RigBParams{}};
  // On the opening branch at 50 %, a 1 % closing move does not lower the pressure (the closing
  // branch is below): it holds, then climbs along the closing branch.
  const double p50 = m.opening_bar(50.0);
  EXPECT_DOUBLE_EQ(m.hysteresis_bar(p50, 49.0, false), p50);
  EXPECT_DOUBLE_EQ(m.hysteresis_bar(p50, 40.0, false), m.closing_bar(40.0));
  // Opening from the closing branch holds too, then follows the opening branch down
  const double c40 = m.closing_bar(40.0);
  EXPECT_DOUBLE_EQ(m.hysteresis_bar(c40, 41.0, true), c40);
  EXPECT_DOUBLE_EQ(m.hysteresis_bar(c40, 50.0, true), m.opening_bar(50.0));
}

TEST(RigBPlant, PulseShorterThanMinimumDoesNothing) {
  RigBPlant plant(quiet_params());
  plant.reset_to_aperture(50.0, true);
  run(plant, 12.0, 0.1);
  run(plant, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 50.0);
  run(plant, 12.0, 0.199);
  run(plant, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 50.0);
  // Repeated short pulses never add up
  for (int i = 0; i < 10; ++i) {
    run(plant, 12.0, 0.15);
    run(plant, 0.0, 0.05);
  }
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 50.0);
}

TEST(RigBPlant, MovesInOnePercentStepsAtFivePercentPerSecond) {
  RigBPlant plant(quiet_params());
  plant.reset_to_aperture(50.0, true);
  run(plant, 12.0, 0.2);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 51.0);
  run(plant, 0.0, 0.1);
  run(plant, 12.0, 0.3);  // 0.3 s: one step, the remainder is forfeit on release
  run(plant, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 52.0);
  run(plant, -12.0, 1.0);  // closing: 5 %/s
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 47.0);
  EXPECT_FALSE(plant.last_motion_opening());
  run(plant, -5.9, 2.0);  // below the hold threshold: nothing
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 47.0);
}

TEST(RigBPlant, Saturates) {
  RigBPlant plant(quiet_params());
  plant.reset_to_aperture(98.0, true);
  run(plant, 12.0, 2.0);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 100.0);
  run(plant, -12.0, 30.0);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 0.0);
  run(plant, 0.0, 20.0);
  EXPECT_NEAR(plant.true_pressure_bar(), 15.6, 1e-6);  // closing branch, 10 % row held below
}

TEST(RigBPlant, HysteresisDependsOnTheApproachDirection) {
  RigBPlant opened(quiet_params()), closed(quiet_params());
  opened.reset_to_aperture(30.0, true);
  run(opened, 12.0, 2.0);  // 30 → 40 % opening
  closed.reset_to_aperture(50.0, false);
  run(closed, -12.0, 2.0);  // 50 → 40 % closing
  ASSERT_DOUBLE_EQ(opened.aperture_pct(), 40.0);
  ASSERT_DOUBLE_EQ(closed.aperture_pct(), 40.0);
  run(opened, 0.0, 20.0);
  run(closed, 0.0, 20.0);
  EXPECT_NEAR(opened.true_pressure_bar(), 12.94, 1e-3);    // Table 2 opening column
  EXPECT_NEAR(closed.true_pressure_bar(), 12.4435, 1e-3);  // Table 2 closing column
}

TEST(RigBPlant, FirstOrderPlusDeadTimeResponse) {
  RigBPlant plant(quiet_params());
  plant.reset_to_aperture(40.0, true);
  const double p0 = plant.true_pressure_bar();
  run(plant, 12.0, 0.2);  // one 1 % step at t = 0.2 s
  const double t_step = plant.time_s();
  ASSERT_DOUBLE_EQ(plant.aperture_pct(), 41.0);
  const double target = plant.static_pressure_bar();
  const double t_r = plant.valve_map().delay_s(41.0, true);
  const double tau = plant.valve_map().tau_s(41.0, true);
  EXPECT_NEAR(t_r, 0.41, 1e-12);
  EXPECT_NEAR(target, 12.94 + 0.1 * (10.499 - 12.94), 1e-12);
  run(plant, 0.0, t_r - 0.01);
  EXPECT_DOUBLE_EQ(plant.true_pressure_bar(), p0);  // dead time: nothing yet
  run(plant, 0.0, 0.01 + tau);
  EXPECT_NEAR(plant.time_s() - t_step, t_r + tau, 1e-9);
  EXPECT_NEAR((plant.true_pressure_bar() - p0) / (target - p0), 1.0 - std::exp(-1.0), 0.01);
}

TEST(RigBPlant, TauScaleSlowsTheLag) {
  RigBParams p = quiet_params();
  p.tau_scale = 2.0;
  RigBPlant slow(p), normal(quiet_params());
  for (RigBPlant* pl : {&slow, &normal}) {
    pl->reset_to_aperture(40.0, true);
    run(*pl, 12.0, 1.0);
    run(*pl, 0.0, 2.0);
  }
  EXPECT_GT(slow.true_pressure_bar(), normal.true_pressure_bar());  // both falling from 12.94
  p.tau_scale = 0.0;
  EXPECT_THROW(RigBPlant{p}, std::invalid_argument);
}

TEST(RigBPlant, ResetToPressureFindsTheNearestStep) {
  RigBPlant plant(quiet_params());
  plant.reset_to_pressure(7.0, false);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 70.0);  // closing column: 7.0 bar at 70 %
  EXPECT_DOUBLE_EQ(plant.true_pressure_bar(), 7.0);
  plant.reset_to_pressure(14.0, true);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 34.0);  // opening: 14.607 at 30 %, 12.94 at 40 % → 33.6 %
  EXPECT_NEAR(plant.true_pressure_bar(), 14.607 - 0.4 * (14.607 - 12.94), 1e-9);
  EXPECT_TRUE(plant.last_motion_opening());
}

TEST(RigBPlant, NoiseOnlyOnMeasuredAndDeterministic) {
  RigBPlant a(RigBParams{}, 5), b(RigBParams{}, 5), c(RigBParams{}, 6);
  double peak = 0.0;
  bool differs = false;
  for (int i = 0; i < 10000; ++i) {
    a.step(0.0, kDt);
    b.step(0.0, kDt);
    c.step(0.0, kDt);
    ASSERT_EQ(a.measured_pressure_bar(), b.measured_pressure_bar());
    ASSERT_DOUBLE_EQ(a.true_pressure_bar(), 6.1185);
    peak = std::max(peak, std::abs(a.measured_pressure_bar() - a.true_pressure_bar()));
    differs = differs || a.measured_pressure_bar() != c.measured_pressure_bar();
  }
  EXPECT_GT(peak, 0.35);  // 000 Fig. 3: about ±0.5 bar
  EXPECT_LT(peak, 0.7);
  EXPECT_TRUE(differs);
}

TEST(RigBPlant, SectionsAndFlow) {
  RigBPlant plant(quiet_params());
  EXPECT_EQ(plant.section_count(), 2);
  EXPECT_EQ(plant.open_nozzle_count(), 10);
  plant.set_sections(0b01);
  EXPECT_EQ(plant.open_nozzle_count(), 5);
  EXPECT_NEAR(plant.nozzle_flow_lpm(), 0.4 * std::sqrt(6.1185 / 3.0), 1e-12);
  EXPECT_NEAR(plant.flow_lpm(), 5 * plant.nozzle_flow_lpm(), 1e-12);
}

TEST(RigBPlant, BadInputAndBadParams) {
  RigBPlant plant(quiet_params());
  EXPECT_EQ(plant.step(12.0, 0.0), StepStatus::InvalidInput);
  EXPECT_EQ(plant.step(std::nan(""), 0.5), StepStatus::InvalidInput);
  EXPECT_DOUBLE_EQ(plant.aperture_pct(), 100.0);
  RigBParams p;
  p.opening[3].tau_s = -1.0;
  try {
    RigBPlant bad(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("RigBParams.opening[3].tau_s"), std::string::npos) << e.what();
  }
  RigBParams q;
  q.hold_threshold_v = 20.0;
  EXPECT_THROW(RigBPlant{q}, std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
