#include "spray/control/section_change_compensator.hpp"
#include "spray/control/section_timing_estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "spray/control/actuator.hpp"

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

// The return valve at its plausible worst ([section_compensation] return_delay_margin_pct,
// return_speed_margin_pct). A valve that is not the model (K_m, dead zone and delay at a
// robustness corner) driven by the daemon's actuator through the plan, its pressure through the
// map and the balance, the sensor one delay late: the highest pressure from the request until
// 0.3 s after the law would resume (the valve held there).
namespace {
struct Corner {
  double km, dz, h;
};
struct ChangeRun {
  double p_max_bar = 0.0;
  double switch_s = -1.0;  // the sections' command, after the request
  double recovery_s = 0.0;  // the pressure's last sample outside ±5 % of p_set, after the request
};
// measured: the plan is given the pressure (as the sensor sees it, unfiltered) every cycle.
// plan_switch_s >= 0: the plan is told the sections' ramp (no dead time) for this change.
ChangeRun run_change(SectionChangeCompensator& c, double n_from, double n_to, double p_set,
               double section_s, const Corner& k, bool measured = false, double plan_switch_s = -1.0,
               double dead_s = 0.0) {
  MotorVoltageActuator act({}, ValveMotion{});
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double dt = 1e-3;
  // Closing sections lower the pressure with the return valve: the slow (0.2 s) direction.
  const double h = k.h * (n_to < n_from ? 0.2 : 0.1);
  const auto lag = static_cast<std::size_t>(std::lround(h / dt));
  std::vector<double> x(1, m.position_for(p_set, n_from));
  ChangeRun r;
  if (!c.begin(0.0, n_from, n_to, p_set, act.position_estimate(), act.feedforward_rate(),
               act.pressure_sign_of_positive_voltage(), plan_switch_s < 0.0 ? -1.0 : dead_s, plan_switch_s))
    return r;
  double held_until = -1.0, p = p_set;
  for (double t = 0.0; held_until < 0.0 || t < held_until; t += dt) {
    const CompensationStep s = c.step(t, measured ? p : std::nan(""));
    if (s.switch_sections && r.switch_s < 0.0) r.switch_s = t;
    if (!s.active && held_until < 0.0) held_until = t + 0.3;
    const ActuatorDemand d{.mode = s.active ? ActuatorMode::Feedforward : ActuatorMode::Hold,
                           .position_target = s.position_target};
    const double u = act.drive(d, dt).voltage_v;
    const double f = std::fabs(u) > k.dz * 2.72 ? u - std::copysign(k.dz * 2.72, u) : 0.0;
    x.push_back(x.back() + k.km * 1.71 * f * dt);
    const double seen = x[x.size() > lag ? x.size() - 1 - lag : 0];
    const double since = t - r.switch_s - dead_s;  // the sections' ramp starts dead_s after their command
    const double ramp = r.switch_s < 0.0 || since < 0.0 ? 0.0 : section_s > 0.0 ? std::min(1.0, since / section_s) : 1.0;
    p = m.pressure_at(seen, n_from + (n_to - n_from) * ramp);
    r.p_max_bar = std::max(r.p_max_bar, p);
    if (std::fabs(p / p_set - 1.0) > 0.05) r.recovery_s = t + dt;
  }
  return r;
}
double worst_pressure_bar(const SectionCompensationParams& params, double n_from, double n_to,
                          double p_set, double section_s, const Corner& k, bool measured = false) {
  SectionChangeCompensator c = rig_a(params);
  return run_change(c, n_from, n_to, p_set, section_s, k, measured).p_max_bar;
}
const double kChanges28[][2] = {{12, 9}, {9, 6}, {6, 3}, {3, 12}, {12, 3}, {12, 6}, {6, 12}};
const SectionCompensationParams kWorst{.max_lead_s = 0.6, .ceiling_bar = 6.4, .handback_s = 0.1,
                                       .delay_margin_frac = 0.25, .speed_margin_frac = 0.2};
}  // namespace

TEST(SectionChangeCompensator, PlannedForTheWorstReturnValveNoCornerExceedsTheSoftLimit) {
  // 5.9 bar (2.8 m/s), 0.6 bar under the 6.5 bar soft limit; every change of sections-2.8.
  const auto& changes = kChanges28;
  const SectionCompensationParams worst = kWorst;
  SectionCompensationParams identified = worst;
  identified.delay_margin_frac = identified.speed_margin_frac = 0.0;
  double identified_max = 0.0, worst_max = 0.0;
  for (const double section_s : {0.0, 0.5}) {
    SectionCompensationParams w = worst, id = identified;
    w.section_switch_s = id.section_switch_s = section_s;
    for (const auto& ch : changes) {
      for (const double km : {0.85, 1.15})
        for (const double dz : {0.85, 1.15})
          for (const double hf : {0.75, 1.25}) {
            const Corner k{km, dz, hf};
            const double p = worst_pressure_bar(w, ch[0], ch[1], 5.9, section_s, k);
            worst_max = std::max(worst_max, p);
            EXPECT_LE(p, 6.5)
                << ch[0] << " -> " << ch[1] << " nozzles, sections " << section_s << " s, K_m x" << km
                << " dz x" << dz << " h x" << hf;
            identified_max = std::max(identified_max, worst_pressure_bar(id, ch[0], ch[1], 5.9, section_s, k));
          }
      // On the model itself the plan keeps its ceiling.
      EXPECT_LE(worst_pressure_bar(w, ch[0], ch[1], 5.9, section_s, {1.0, 1.0, 1.0}), 6.4 + 0.02);
    }
  }
  // Planned on the identified valve alone, some corner goes over it.
  std::printf("  highest pressure over the corners: %.2f bar planned for the worst, %.2f on the model alone\n",
              worst_max, identified_max);
  EXPECT_GT(identified_max, 6.5);
}

TEST(SectionChangeCompensator, TheWorstReturnValveCostsNothingWhereTheCeilingIsFar) {
  // At 3 bar neither a slow nor a fast return valve brings any change near 6.4 bar: the same plan.
  SectionChangeCompensator a = rig_a();
  SectionChangeCompensator b = rig_a({.delay_margin_frac = 0.25, .speed_margin_frac = 0.2});
  for (const auto& ch : {std::pair{12, 3}, std::pair{3, 12}, std::pair{12, 9}}) {
    ASSERT_TRUE(a.begin(0.0, ch.first, ch.second, 3.0, 0.0, kRate, +1));
    ASSERT_TRUE(b.begin(0.0, ch.first, ch.second, 3.0, 0.0, kRate, +1));
    EXPECT_NEAR(a.plan().lead_s, b.plan().lead_s, 1e-6);
    EXPECT_NEAR(a.plan().x_to, b.plan().x_to, 1e-9);
  }
}

TEST(SectionChangeCompensator, TheSwitchWaitsUntilThePressureShowsTheValveFarEnough) {
  // Closing at 5.9 bar with instant valves, the pressure given: at every corner no higher than
  // the soft limit; on the model itself the sections switch when the identified plan says.
  for (const auto& ch : kChanges28) {
    if (ch[1] > ch[0]) continue;
    SectionChangeCompensator model = rig_a(kWorst);
    const ChangeRun on_model = run_change(model, ch[0], ch[1], 5.9, 0.0, {1.0, 1.0, 1.0}, true);
    SectionChangeCompensator identified = rig_a({.max_lead_s = 0.6, .ceiling_bar = 6.4, .handback_s = 0.1});
    const ChangeRun planned = run_change(identified, ch[0], ch[1], 5.9, 0.0, {1.0, 1.0, 1.0});
    EXPECT_NEAR(on_model.switch_s, planned.switch_s, 0.004) << ch[0] << " -> " << ch[1];
    for (const double km : {0.85, 1.15})
      for (const double dz : {0.85, 1.15})
        for (const double hf : {0.75, 1.25}) {
          SectionChangeCompensator c = rig_a(kWorst);
          const ChangeRun r = run_change(c, ch[0], ch[1], 5.9, 0.0, {km, dz, hf}, true);
          EXPECT_LE(r.p_max_bar, 6.5) << ch[0] << " -> " << ch[1] << " K_m x" << km << " dz x" << dz << " h x" << hf;
          // A late or slow valve is waited for; never past max_lead_s.
          EXPECT_LE(r.switch_s, 0.6 + 1e-9);
        }
  }
}

TEST(SectionChangeCompensator, LearnsTheReturnValveSpeedFromAChange) {
  // K_m +15 %: at full voltage 1.15 × (12 − 2.72) / (12 − 2.72) = 1.15 times the model.
  SectionChangeCompensator c = rig_a(kWorst);
  EXPECT_EQ(c.learnt_speed_moves(), 0);
  (void)run_change(c, 12, 9, 5.9, 0.0, {1.15, 1.0, 1.0}, true);
  EXPECT_EQ(c.learnt_speed_moves(), 1);
  EXPECT_NEAR(c.learnt_speed_ratio(), 1.15, 0.03);
  // The next change plans for it: the drive is the model's move over the learnt speed.
  (void)run_change(c, 9, 12, 5.9, 0.0, {1.15, 1.0, 1.0}, true);
  ASSERT_TRUE(c.begin(0.0, 12, 9, 5.9, 0.0, kRate, +1));
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double dx = m.position_for(5.9, 9) - m.position_for(5.9, 12);
  EXPECT_NEAR(c.plan().x_to, dx / c.learnt_speed_ratio(), 1e-6);
  // Moves shorter than kLearnMinDeg (12 -> 9 at 3 bar: 0.7°) are not used.
  SectionChangeCompensator d = rig_a(kWorst);
  (void)run_change(d, 12, 9, 3.0, 0.0, {1.15, 1.0, 1.0}, true);
  EXPECT_EQ(d.learnt_speed_moves(), 0);
}

namespace {
// A closing ramp planned at the fast end of its learnt range (no dead time, 0.6 s) on valves that
// start 50 ms late and take 0.65 s; the plant is the model itself, the return valve follows the
// target at full voltage and shows in the pressure 0.2 s (delay_lower_s) later.
struct RampRun {
  double p_min_bar = 1e9, p_max_bar = 0.0, retimed_s = 0.0;
  ValveTiming learnt{};  // a closing valve's dead time from the pressure's onset (onset_sample())
};
RampRun run_late_ramp(bool retime) {
  SectionCompensationParams p{.max_lead_s = 0.6, .ceiling_bar = 6.4, .handback_s = 0.03};
  p.retime_from_pressure = retime;
  SectionChangeCompensator c = rig_a(p);
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double p_set = 5.9, x0 = m.position_for(p_set, 12);
  const SectionRamp ramps[] = {{-3.0, 0.0, 0.6}, {-3.0, 0.0, 0.6}};
  c.set_section_ramps(ramps, 2);
  EXPECT_TRUE(c.begin(0.0, 12, 6, p_set, 0.0, kRate, +1, 0.0, 0.6, 0.0, 0.0, /*hold_s=*/0.8));
  const double dt = 0.001, h = 0.2;
  std::vector<double> est(1, 0.0);
  double x = 0.0, p_meas = p_set;
  RampRun r{};
  SectionTimingEstimator timing({}, 4);
  timing.observe(0.0, 0b1111, 0b1111);
  bool commanded = false;
  for (int k = 1; k < 1500; ++k) {
    const double t = k * dt;
    const CompensationStep s = c.step(t, p_meas);
    if (!s.active) break;
    if (s.switch_sections && !commanded) timing.observe(t, 0b0011, 0b1111);  // two sections close
    commanded = commanded || s.switch_sections;
    if (const auto& o = c.onset_sample(); o.valid) timing.pressure_onset(o.since_command_s, o.frac_early, o.frac_late);
    x += std::clamp(s.position_target - x, -kRate * dt, kRate * dt);
    est.push_back(x);
    const double since_cmd = t - c.plan().lead_s - 0.05;
    const double n = 12.0 - 6.0 * std::clamp(since_cmd / 0.65, 0.0, 1.0);
    const int lag = static_cast<int>(h / dt);
    const double seen = k > lag ? est[static_cast<std::size_t>(k - lag)] : 0.0;
    p_meas = m.pressure_at(x0 + seen, n);
    // The highest from the command on; the lowest once a re-timing can show (a delay later).
    if (since_cmd > 0.0) r.p_max_bar = std::max(r.p_max_bar, p_meas);
    if (since_cmd > 0.3 && since_cmd < 0.65) r.p_min_bar = std::min(r.p_min_bar, p_meas);
    r.retimed_s = c.plan().retimed_s;
  }
  r.learnt = timing.timing(3, false);
  return r;
}
}  // namespace

TEST(SectionChangeCompensator, AClosingRampIsReTimedToTheValvesThePressureShows) {
  const RampRun planned = run_late_ramp(false), retimed = run_late_ramp(true);
  // Planned at the fast end the late valves leave the pressure low through the ramp...
  EXPECT_LT(planned.p_min_bar / 5.9 - 1.0, -0.04);
  // ... re-timed to them, once the re-timing shows (a delay later), it stays within 2.5 % of
  // p_set, and never goes more than 1 % above it.
  EXPECT_GT(retimed.retimed_s, 0.03);
  EXPECT_LE(retimed.retimed_s, 0.2 + 1e-9);  // the slowest plausible end: hold 0.8 − 0.6
  EXPECT_GT(retimed.p_min_bar / 5.9 - 1.0, -0.025);
  EXPECT_LT(retimed.p_max_bar, 5.9 * 1.01);
  // The ramp's onset in the pressure is the valves' 50-ms dead time, re-timed or not (the return
  // valve's delay known exactly here: both bounds are the same).
  for (const RampRun* r : {&planned, &retimed}) {
    EXPECT_EQ(r->learnt.dead_switches, 1);
    EXPECT_NEAR(r->learnt.dead_early_s, 0.05, 0.01);
    EXPECT_NEAR(r->learnt.dead_late_s, 0.05, 0.01);
  }
  std::printf("late ramp, p min / max bar: planned %.3f / %.3f, re-timed %.3f / %.3f (by %.3f s)\n",
              planned.p_min_bar, planned.p_max_bar, retimed.p_min_bar, retimed.p_max_bar, retimed.retimed_s);
}

namespace {
// The filters' unit-ramp response with no filter: the pressure shows the move at once.
SectionCompensationParams learning_delay() {
  SectionCompensationParams p = kWorst;
  p.learn_delay = true;
  for (std::size_t i = 0; i < p.filter_ramp_response.size(); ++i)
    p.filter_ramp_response[i] = static_cast<double>(i + 1) * p.filter_dt_s;
  return p;
}
}  // namespace

TEST(SectionChangeCompensator, AnInstantChangeOnALateReturnValveSwitchesAtTheSplitOnceItsDelayIsLearnt) {
  // 12 -> 6 at 3 bar (2.0 m/s), instant section valves, a return valve 25 % later than identified
  // (0.25 s instead of 0.2 s). The first change switches before its move shows (the delay is
  // then at least that long), the next two show the onset before their switch, the fourth aims
  // with it and peaks as the identified plan does on the identified valve.
  const Corner late{1.0, 1.0, 1.25}, model{1.0, 1.0, 1.0};
  SectionChangeCompensator nominal = rig_a(kWorst);
  const double p_model = run_change(nominal, 12, 6, 3.0, 0.0, model, true).p_max_bar;
  SectionChangeCompensator fixed = rig_a(kWorst);
  const double p_fixed = run_change(fixed, 12, 6, 3.0, 0.0, late, true).p_max_bar;
  SectionChangeCompensator c = rig_a(learning_delay());
  EXPECT_TRUE(std::isnan(c.learnt_delay_s(false)));
  const double p_first = run_change(c, 12, 6, 3.0, 0.0, late, true).p_max_bar;
  EXPECT_GT(c.learnt_delay_s(false), 0.2);  // bounded from below
  EXPECT_EQ(c.learnt_delay_samples(false), 0);
  // The second and third show the onset before the switch; the second alone does not count yet.
  (void)run_change(c, 12, 6, 3.0, 0.0, late, true);
  EXPECT_EQ(c.learnt_delay_samples(false), 0);
  (void)run_change(c, 12, 6, 3.0, 0.0, late, true);
  EXPECT_EQ(c.learnt_delay_samples(false), 1);
  EXPECT_NEAR(c.learnt_delay_s(false), 0.25, 0.005);
  // Not measured the other way: the raising delay is taken 25 % longer as well.
  EXPECT_NEAR(c.aim_delay_s(true), 0.125, 0.003);
  const double p_learnt = run_change(c, 12, 6, 3.0, 0.0, late, true).p_max_bar;
  std::printf("12 -> 6 at 3 bar, peak bar: identified valve %.3f; 25 %% late %.3f, learnt %.3f (%.3f s)\n",
              p_model, p_fixed, p_learnt, c.learnt_delay_s(false));
  EXPECT_NEAR(p_first, p_fixed, 1e-9);  // the first change is the identified plan
  EXPECT_GT(p_fixed, 1.15 * p_model);   // the late valve's jump without learning
  EXPECT_NEAR(p_learnt, p_model, 0.01 * p_model);
  // Without learning the plans stay on the identified delay.
  SectionChangeCompensator off = rig_a(kWorst);
  for (int i = 0; i < 4; ++i) (void)run_change(off, 12, 6, 3.0, 0.0, late, true);
  EXPECT_TRUE(std::isnan(off.learnt_delay_s(false)));
}

TEST(SectionChangeCompensator, AStepLikeClosingRampIsCommandedForItsFastEndsFinish) {
  // 12 -> 6 at 5.9 bar (2.8 m/s) on 50-ms closing ramps, planned as an instant switch: the new
  // nozzles are all closed only at the ramp's end, so the command goes that much before the
  // return valve reaches the angle where they hold the ceiling. Recovery (±5 %) cannot come
  // before that angle: the corner's delay plus its full-voltage travel there.
  const AngleMapModel m(ValveMapParams{}, rig_a_balance());
  const double to_ceiling = std::fabs(m.position_for(6.4, 6) - m.position_for(5.9, 12));
  double worst_late = -1.0;
  for (const double km : {0.85, 1.0, 1.15})
    for (const double dz : {0.85, 1.0, 1.15})
      for (const double hf : {0.75, 1.0, 1.25}) {
        SectionCompensationParams params = learning_delay();
        params.section_switch_s = 0.05;
        SectionChangeCompensator c = rig_a(params);
        ChangeRun r;
        for (int i = 0; i < 4; ++i) {  // the return valve's speed and delay learnt from the first
          r = run_change(c, 12, 6, 5.9, 0.05, {km, dz, hf}, true);
          EXPECT_LE(r.p_max_bar, 6.5) << "K_m x" << km << " dz x" << dz << " h x" << hf << " change " << i;
        }
        EXPECT_LE(r.p_max_bar, 6.5) << "K_m x" << km << " dz x" << dz << " h x" << hf;
        const double at_ceiling = hf * 0.2 + to_ceiling / (km * 1.71 * (12.0 - dz * 2.72));
        const double late = r.switch_s + 0.05 - at_ceiling;  // the ramp's end after that angle
        EXPECT_LE(late, 0.02) << "K_m x" << km << " dz x" << dz << " h x" << hf;
        worst_late = std::max(worst_late, late);
      }
  std::printf("  step-like 12 -> 6 at 5.9 bar: closed at most %.3f s after the ceiling's angle\n", worst_late);
}

TEST(SectionChangeCompensator, AClosingRampPlannedAsASwitchWaitsForAMoveItHasNotSeenYet) {
  // 12 -> 3 at 5.9 bar on 0.25-s closing ramps after a 50-ms dead time, told exactly (no
  // uncertainty), planned as an instant switch for its ramp's finish, the daemon's filter lag.
  // The gate must not count on the return valve moving before its longest delay: released on a
  // move not seen yet, the ramp closes the nozzles while the valve still waits (7.9 bar on the
  // identified K_m with the delay 25 % long). The other K_m corners are printed: the plan's
  // margins, not the gate, decide those (up to 6.7 bar at K_m -15 % dz +15 %).
  double others = 0.0;
  for (const double km : {0.85, 1.0, 1.15})
    for (const double dz : {0.85, 1.0, 1.15})
      for (const double hf : {0.75, 1.0, 1.25}) {
        SectionCompensationParams params = learning_delay();
        params.filter_lag_s = 0.033;  // the daemon's filters at the defaults
        params.delay_margin_frac = 0.2;
        SectionChangeCompensator c = rig_a(params);
        double p_max = 0.0;
        for (int i = 0; i < 3; ++i)
          p_max = std::max(p_max, run_change(c, 12, 3, 5.9, 0.25, {km, dz, hf}, true, 0.25, 0.05).p_max_bar);
        if (km == 1.0) EXPECT_LE(p_max, 6.5) << "dz x" << dz << " h x" << hf;
        else others = std::max(others, p_max);
      }
  std::printf("  told 0.25-s 12 -> 3 ramps at 5.9 bar: highest %.2f bar at the K_m corners\n", others);
}

TEST(SectionChangeCompensator, AfterARaisingMoveTheLawResumesOnlyOnceALoweringOneWouldShowItsEnd) {
  // 6 -> 12 at 5.9 bar, the pressure in the band at the plan's end: the valve is held until the
  // lowering delay at its longest (0.2 s × 1.25) has passed since the estimate stopped; a law
  // reversing it sooner would see, through the longer delay, the valve still short of its end.
  // Without a pressure the law resumes at the plan's end.
  const auto end_of_plan = [](double p_bar) {
    SectionChangeCompensator c = rig_a(kWorst);
    EXPECT_TRUE(c.begin(0.0, 6, 12, 5.9, 0.0, kRate, +1));
    double t = 0.0;
    for (; t < 3.0 && c.step(t, p_bar).active; t += 1e-3) {}
    return std::pair{t, std::fabs(c.plan().x_to - c.plan().x_from) / kRate};
  };
  const auto [t_in_band, move_s] = end_of_plan(5.9);
  const auto [t_no_pressure, unused] = end_of_plan(std::nan(""));
  EXPECT_GE(t_in_band, move_s + 0.25 - 1e-3);
  EXPECT_LE(t_in_band, move_s + 0.25 + 2e-3);
  EXPECT_LT(t_no_pressure, move_s + 0.25 - 0.02);
  std::printf("  6 -> 12 at 5.9 bar: move %.3f s, law resumes at %.3f s (in band), %.3f s (no pressure)\n",
              move_s, t_in_band, t_no_pressure);
}

TEST(SectionChangeCompensator, AClosingRampOnAnEarlyReturnValveIsFollowedWithItsLearntDelay) {
  // 12 -> 6 at 3 bar, a return valve 25 % earlier than identified (0.15 s instead of 0.2 s).
  // Instant changes learn its delay; a 0.4-s closing ramp is then led by it, not by the
  // identified delay's longest, and recovers sooner, still below the ceiling.
  const Corner early{1.0, 1.0, 0.75};
  SectionChangeCompensator c = rig_a(learning_delay());
  for (int i = 0; i < 3; ++i) (void)run_change(c, 12, 6, 3.0, 0.0, early, true);
  ASSERT_GE(c.learnt_delay_samples(false), 1);
  EXPECT_NEAR(c.learnt_delay_s(false), 0.15, 0.01);
  SectionChangeCompensator fresh = rig_a(learning_delay());
  const ChangeRun identified = run_change(fresh, 12, 6, 3.0, 0.4, early, true, 0.4);
  const ChangeRun learnt = run_change(c, 12, 6, 3.0, 0.4, early, true, 0.4);
  std::printf("0.4-s 12 -> 6 ramp at 3 bar, early valve: command %.3f / %.3f s, recovery %.3f / %.3f s, "
              "peak %.3f / %.3f bar (identified / learnt delay)\n",
              identified.switch_s, learnt.switch_s, identified.recovery_s, learnt.recovery_s,
              identified.p_max_bar, learnt.p_max_bar);
  EXPECT_LT(learnt.switch_s, identified.switch_s - 0.03);
  EXPECT_LT(learnt.recovery_s, identified.recovery_s);
  EXPECT_LE(learnt.p_max_bar, 6.4);
  // A learnt delay longer than identified leaves a closing ramp's lead as it was.
  SectionChangeCompensator late = rig_a(learning_delay());
  for (int i = 0; i < 3; ++i) (void)run_change(late, 12, 6, 3.0, 0.0, {1.0, 1.0, 1.25}, true);
  ASSERT_GE(late.learnt_delay_samples(false), 1);
  SectionChangeCompensator fresh2 = rig_a(learning_delay());
  EXPECT_NEAR(run_change(late, 12, 6, 3.0, 0.4, {1.0, 1.0, 1.25}, true, 0.4).switch_s,
              run_change(fresh2, 12, 6, 3.0, 0.4, {1.0, 1.0, 1.25}, true, 0.4).switch_s, 1e-9);
}
