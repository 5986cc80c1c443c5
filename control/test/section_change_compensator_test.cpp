#include "spray/control/section_change_compensator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

using namespace spray::control;

namespace {
// rigs.md: Q_p = 40 L/min, 12 ISO 03 nozzles at the map's nominal, K_n = 1.2/√3 L/min per √bar.
SectionBalanceParams rig_a_balance() { return {.pump_flow_lpm = 40.0, .nominal_nozzles = 12}; }

SectionChangeCompensator rig_a(SectionCompensationParams p = {}) {
  return SectionChangeCompensator(p, std::make_unique<AngleMapModel>(ValveMapParams{}, rig_a_balance()));
}
constexpr double kRate = 1.71 * (12.0 - 2.72);  // °/s at full voltage
}  // namespace

TEST(AngleMapModel, ReproducesTheRigsMdJumpsAtAFixedAngle) {
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double x = m.position_for(3.0, 12);
  EXPECT_NEAR(m.pressure_at(x, 12), 3.0, 1e-9);
  EXPECT_NEAR(m.pressure_at(x, 3) / 3.0 - 1.0, 0.88, 0.02);  // 12 -> 3: ≈ 5.6 bar
  EXPECT_NEAR(m.pressure_at(x, 9) / 3.0 - 1.0, 0.21, 0.01);  // 12 -> 9: ≈ 3.6 bar
  EXPECT_NEAR(x - m.position_for(3.0, 3), 1.8, 0.1);         // 71.5 -> 69.7°
}

TEST(SectionChangeCompensator, InstantValvesSplitTheJumpAtTheRigsMdFloor) {
  SectionChangeCompensator c = rig_a();
  ASSERT_TRUE(c.begin(10.0, 12, 3, 3.0, /*x_now=*/0.0, kRate, +1));
  const SectionChangePlan& p = c.plan();
  const double before = p.p_before_switch_bar / 3.0 - 1.0, after = p.p_after_switch_bar / 3.0 - 1.0;
  EXPECT_NEAR(before, -after, 1e-3);           // equal deviations either side
  EXPECT_NEAR(after, 0.26, 0.02);              // rigs.md: 12 -> 3 at 3 bar, ±26 %
  EXPECT_LT(p.x_to, p.x_mid);                  // the return valve opens ...
  EXPECT_LT(p.x_mid, p.x_from);                // ... part-way before the switch
  // Lowering the pressure is the 0.2 s direction; the sections wait for delay + travel to x_mid.
  EXPECT_NEAR(p.lead_s, 0.2 + (p.x_from - p.x_mid) / kRate, 1e-9);
  // Before the lead the old sections stay commanded and the valve is driven to x_to.
  CompensationStep s = c.step(10.0 + 0.5 * p.lead_s);
  EXPECT_TRUE(s.active);
  EXPECT_FALSE(s.switch_sections);
  EXPECT_DOUBLE_EQ(s.position_target, p.x_to);
  s = c.step(10.0 + p.lead_s + 1e-6);
  EXPECT_TRUE(s.switch_sections);
  s = c.step(p.handback_at_s);
  EXPECT_FALSE(s.active);
  EXPECT_TRUE(s.switch_sections);
  EXPECT_FALSE(c.active());
}

TEST(SectionChangeCompensator, OneSectionOfFourAt3BarIsTheNinePercentFloor) {
  SectionChangeCompensator c = rig_a();
  ASSERT_TRUE(c.begin(0.0, 12, 9, 3.0, 0.0, kRate, +1));
  EXPECT_NEAR(c.plan().p_after_switch_bar / 3.0 - 1.0, 0.09, 0.01);  // rigs.md ±9 %
}

TEST(SectionChangeCompensator, NearTheTopOfTheWindowTheSplitStaysBelowTheCeiling) {
  SectionChangeCompensator c = rig_a({.ceiling_bar = 6.4});
  // 5.9 bar (2.8 m/s): 12 -> 9 at a fixed angle would be 7.7 bar.
  ASSERT_TRUE(c.begin(0.0, 12, 9, 5.9, 0.0, kRate, +1));
  EXPECT_LE(c.plan().p_after_switch_bar, 6.4 + 1e-6);
  EXPECT_NEAR(c.plan().p_before_switch_bar / 5.9 - 1.0, -0.15, 0.03);  // rigs.md 15 %
  // Re-opening: the valve first raises the pressure, but never above the ceiling.
  ASSERT_TRUE(c.begin(0.0, 9, 12, 5.9, 0.0, kRate, +1));
  EXPECT_LE(c.plan().p_before_switch_bar, 6.4 + 1e-6);
  EXPECT_GT(c.plan().x_to, c.plan().x_from);  // closing the return valve raises the pressure
  EXPECT_NEAR(c.plan().lead_s, 0.1 + (c.plan().x_mid - c.plan().x_from) / kRate, 1e-9);
}

TEST(SectionChangeCompensator, TheLeadIsBounded) {
  SectionChangeCompensator c = rig_a({.max_lead_s = 0.05});
  ASSERT_TRUE(c.begin(0.0, 12, 3, 3.0, 0.0, kRate, +1));
  EXPECT_DOUBLE_EQ(c.plan().lead_s, 0.05);
}

TEST(SectionChangeCompensator, RampingSectionValvesAreFollowedOneDelayAhead) {
  SectionChangeCompensator c = rig_a({.section_switch_s = 0.5});
  ASSERT_TRUE(c.begin(0.0, 12, 3, 3.0, 5.0, kRate, +1));
  const SectionChangePlan& p = c.plan();
  EXPECT_NEAR(p.lead_s, 0.2, 1e-9);  // 1.8° in 0.5 s is within the valve's 15.9 °/s
  // The valve's target ramps over the section valves' ramp, from the start of the request.
  EXPECT_NEAR(c.step(0.0).position_target, p.x_from, 1e-9);
  const double mid = c.step(0.25).position_target;
  EXPECT_LT(mid, p.x_from);
  EXPECT_GT(mid, p.x_to);
  EXPECT_NEAR(c.step(0.55).position_target, p.x_to, 1e-9);
  EXPECT_NEAR(p.handback_at_s, 0.2 + 0.5 + 0.03, 1e-9);
}

TEST(SectionChangeCompensator, NoPlanWhereTheValveNeedNotMoveOrTheBoomIsClosed) {
  SectionChangeCompensator c = rig_a();
  EXPECT_FALSE(c.begin(0.0, 12, 0, 3.0, 0.0, kRate, +1));   // all closed: the supervisor's case
  EXPECT_FALSE(c.begin(0.0, 0, 12, 3.0, 0.0, kRate, +1));   // spraying starts
  EXPECT_FALSE(c.begin(0.0, 12, 9, std::nan(""), 0.0, kRate, +1));
  SectionChangeCompensator off = rig_a({.enabled = false});
  EXPECT_FALSE(off.begin(0.0, 12, 9, 3.0, 0.0, kRate, +1));
  // A map that does not depend on the nozzles (no balance): nothing to do.
  SectionChangeCompensator flat({}, std::make_unique<AngleMapModel>(ValveMapParams{}, SectionBalanceParams{}));
  EXPECT_FALSE(flat.begin(0.0, 12, 9, 3.0, 0.0, kRate, +1));
}

TEST(SectionChangeCompensator, TheApertureMapOfRigBPlansTheSameWay) {
  // 000 Table 2's shape: the pressure falls as the aperture opens; with a pump balance a section
  // closing needs the valve to open.
  StaticMapFeedforwardParams map{{10, 30, 50, 70, 100}, {15.5, 11.0, 8.5, 7.0, 6.1}};
  SectionChangeCompensator c({.max_lead_s = 2.0, .ceiling_bar = 16.0, .delay_raise_s = 0.5, .delay_lower_s = 0.5},
                             std::make_unique<ApertureMapModel>(map, SectionBalanceParams{
                                 .pump_flow_lpm = 40.0, .nominal_nozzles = 10}));
  ASSERT_TRUE(c.begin(0.0, 10, 5, 9.0, 45.0, 50.0, -1));  // a fast valve: the split is reached within the lead
  EXPECT_GT(c.plan().x_to, 45.0);
  EXPECT_NEAR(c.plan().p_before_switch_bar / 9.0 - 1.0, -(c.plan().p_after_switch_bar / 9.0 - 1.0), 2e-3);
  EXPECT_THROW(ApertureMapModel({}, {}), std::invalid_argument);
}

TEST(SectionChangeCompensator, RefusesBadParameters) {
  EXPECT_THROW(rig_a({.max_lead_s = -1.0}), std::invalid_argument);
  EXPECT_THROW(rig_a({.section_switch_s = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(SectionChangeCompensator({}, nullptr), std::invalid_argument);
}

// Learnt section valves (section_timing_estimator.hpp): each valve on its own ramp; the law is held
// back until the slowest plausible valve is there, or until the feedback says they all are.
TEST(SectionChangeCompensator, EachValveOnItsOwnRampAndHeldForTheSlowest) {
  SectionChangeCompensator c = rig_a();
  // 12 -> 6: section 3 closes in 0.2 s at once, section 4 in 0.4 s after 0.1 s of dead time.
  const SectionRamp ramps[] = {{-3.0, 0.0, 0.2}, {-3.0, 0.1, 0.4}};
  c.set_section_ramps(ramps, 2);
  ASSERT_TRUE(c.begin(0.0, 12, 6, 3.0, 0.0, kRate, +1, 0.0, 0.5, 0.0, 0.0, /*hold_s=*/1.2));
  const SectionChangePlan& p = c.plan();
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double x0 = m.position_for(3.0, 12);
  // Valve time τ holds p_set for the nozzles the sensor will see one delay (0.2 s) later.
  const double tau = p.lead_s - 0.2 + 0.2;  // 0.2 s after the command reaches the nozzles
  const double n = 12 - 3.0 * 1.0 - 3.0 * (0.1 / 0.4);
  EXPECT_NEAR(c.step(tau).position_target, m.position_for(3.0, n) - x0, 1e-6);
  EXPECT_GE(p.handback_at_s, p.lead_s + 1.2);  // the slowest plausible valve
  // Both sections report closed early: the valve finishes its move, the law resumes after it.
  const double t_fb = p.lead_s + 0.5;
  c.sections_settled(t_fb);
  EXPECT_DOUBLE_EQ(c.step(t_fb).position_target, p.x_to);
  EXPECT_LT(c.plan().handback_at_s, p.lead_s + 1.2);
  EXPECT_TRUE(c.step(t_fb + 0.1).active);
  EXPECT_FALSE(c.step(c.plan().handback_at_s).active);
}

// Instant valves whose switch may come early or late: aimed at the expected switch, and neither
// end of the window above the ceiling.
TEST(SectionChangeCompensator, AnUncertainSwitchKeepsBothEndsBelowTheCeiling) {
  SectionChangeCompensator exact = rig_a();
  ASSERT_TRUE(exact.begin(0.0, 3, 12, 5.0, 0.0, kRate, +1));
  SectionChangeCompensator late = rig_a();
  ASSERT_TRUE(late.begin(0.0, 3, 12, 5.0, 0.0, kRate, +1, 0.0, 0.0, 0.0, /*plus=*/0.2));
  // The old nozzles still open 0.2 s after the planned switch: the split moves earlier.
  EXPECT_LT(late.plan().lead_s, exact.plan().lead_s);
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double x_from = m.position_for(5.0, 3);
  // The latest switch sees the valve where its target was one delay (0.1 s) before.
  const double t_late = late.plan().lead_s + 0.2;
  double x = late.plan().x_from;
  for (double t = 0.0; t < t_late - 0.1; t += 1e-3)  // full speed toward the target
    x += std::clamp(late.step(t).position_target - x, -kRate * 1e-3, kRate * 1e-3);
  EXPECT_LE(m.pressure_at(x_from + (x - late.plan().x_from), 3), 6.4 + 0.05);
}
