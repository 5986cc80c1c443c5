// Rig A analysis on synthetic records (002's valve written out in synthetic_records.hpp, with
// rigs.md's pump ripple and noise): each experiment's figure comes back, and the sliding-mode
// design meets the paper's conditions.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "spray/control/stability.hpp"
#include "spray/tune/rig_a_analysis.hpp"
#include "synthetic_records.hpp"

namespace {

using namespace spray::tune;

RigAAnalysisParams params() {
  RigAAnalysisParams p;
  p.filters = test::rig_a_filters();
  return p;
}

TEST(TuneRigABreakaway, FindsC1InBothDirections) {
  test::SynthRigA rig;
  for (int dir : {1, -1}) {
    // 0.25 V/s from 0 V: 3.0 V at 13 s; stopped at 13.6 s.
    const Segment ramp = rig.ramp(dir, 0.25, 1.0, 13.6, 15.0);
    const auto b = analyze_breakaway(ramp, dir > 0 ? rig.h_up : rig.h_down, params());
    EXPECT_NEAR(b.u_breakaway_v, rig.c1, 0.05) << dir;
    EXPECT_GT(b.u_at_detect_v, b.u_breakaway_v);  // the threshold comes later
    // Forgetting the delay costs ramp·h: visible, small.
    const auto b0 = analyze_breakaway(ramp, 0.0, params());
    EXPECT_NEAR(b0.u_breakaway_v - b.u_breakaway_v, 0.25 * (dir > 0 ? rig.h_up : rig.h_down), 0.02);
  }
  // A ramp that stops inside the dead zone shows nothing.
  EXPECT_THROW(analyze_breakaway(rig.ramp(1, 0.25, 1.0, 10.0, 12.0), 0.1, params()), std::invalid_argument);
}

TEST(TuneRigAPulse, DelayAndSpeedPerDirection) {
  test::SynthRigA rig;
  for (int dir : {1, -1}) {
    for (double u : {4.5, 6.0, 8.5}) {
      const auto q = analyze_pulse(rig.pulse(dir, u, 1.0, 0.3, 2.5), params());
      // Noise moves the fitted onset by ~0.03° / speed: ±10 ms at 3 °/s, ±3 ms at 10 °/s.
      EXPECT_NEAR(q.delay_s, dir > 0 ? rig.h_up : rig.h_down, u < 5.0 ? 0.012 : 0.006) << dir << " " << u;
      EXPECT_NEAR(q.velocity_deg_per_s, rig.k_m * (u - rig.c0), 0.01 * rig.k_m * (u - rig.c0)) << dir << " " << u;
      EXPECT_GT(q.detect_lag_s, 0.02);  // what a bare threshold on the causal filter would add
    }
  }
}

TEST(TuneRigAValveGain, LineThroughSpeedsGivesKmAndC0) {
  test::SynthRigA rig;
  std::vector<PulseResult> pulses;
  for (double u : {4.0, 5.5, 7.0, 8.5}) pulses.push_back(analyze_pulse(rig.pulse(-1, u, 1.0, 0.25, 2.5), params()));
  const auto g = fit_valve_gain(pulses, -1);
  EXPECT_NEAR(g.k_m_deg_per_vs, rig.k_m, 0.02);
  EXPECT_NEAR(g.c0_v, rig.c0, 0.05);
  EXPECT_THROW(fit_valve_gain(pulses, +1), std::invalid_argument);  // no pulse that way
}

TEST(TuneRigAReactionCurve, IntegratingPlantTable1) {
  test::SynthRigA rig;
  const Segment step = rig.pulse(1, 4.0, 1.0, 0.45, 2.5);
  const auto r = analyze_step_integrating(step, rig.c0, params());
  const spray::control::ValveMap map;
  const double s_map = map_slope_bar_per_deg(map, 3.8);  // mid-ramp
  EXPECT_NEAR(r.apparent_delay_s, rig.h_up, 0.01);
  EXPECT_NEAR(r.r_bar_per_vs, rig.k_m * s_map, 0.1 * rig.k_m * s_map);
  EXPECT_NEAR(r.pi.kp, 0.9 / (r.r_bar_per_vs * r.apparent_delay_s), 1e-9);  // 000 Table 1, PI
  EXPECT_NEAR(r.pi.ti_s, 3.33 * r.apparent_delay_s, 1e-9);
  EXPECT_NEAR(r.pid.td_s, 0.5 * r.apparent_delay_s, 1e-9);
  EXPECT_THROW(analyze_step_integrating(step, 4.5, params()), std::invalid_argument);  // inside the dead zone
}

TEST(TuneRigASmc2Design, MeetsThePapersConditions) {
  RigAIdentification id;
  id.k_m_deg_per_vs = {1.71, "t"};
  id.c0_v = {2.72, "t"};
  id.c1_v = {3.0, "t"};
  id.h_up_s = {0.1, "t"};
  id.h_down_s = {0.2, "t"};
  const Smc2DesignParams dp;
  const auto d = design_smc2(id, dp, spray::control::SlidingModeParams{});
  EXPECT_NEAR(d.h_max, 0.22, 1e-9);
  EXPECT_NEAR(d.e_bound, std::numbers::pi / (2 * 0.22), 1e-9);  // 002 Theorem 1
  EXPECT_LT(d.e, d.e_bound);
  EXPECT_NEAR(d.e, 0.5 * d.e_bound, 0.01);
  EXPECT_GT(d.u_d / d.k_m, d.c1);     // 002 §4
  EXPECT_GT(d.m1, 0.0);               // eq. 17-18
  EXPECT_GT(d.u_d, d.k_m * d.c0);     // Theorem 2
  EXPECT_TRUE(d.check.warnings().empty()) << d.check.warnings().front();
  EXPECT_TRUE(d.params.observer.follow_direction);
  EXPECT_DOUBLE_EQ(d.params.observer.h_hat_close_s, 0.2);
  EXPECT_FALSE(spray::control::check_observer_gain(d.e, d.h_max).has_value());

  id.c0_v = {3.1, "t"};  // measured above c1: the law needs c0 <= c1
  const auto d2 = design_smc2(id, dp, spray::control::SlidingModeParams{});
  EXPECT_DOUBLE_EQ(d2.c0, d2.c1);
  EXPECT_EQ(d2.notes.size(), 1u);
  id.h_up_s = {0.0, "t"};
  EXPECT_THROW(design_smc2(id, dp, spray::control::SlidingModeParams{}), std::invalid_argument);
}

}  // namespace
