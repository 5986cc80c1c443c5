// Rig B analysis on synthetic FOPDT steps (000 Fig. 4 with a ±0.35 bar pump ripple): the model
// comes back, Table 1's PI follows from it, and the bands take the mean of their steps.
#include <gtest/gtest.h>

#include <cmath>

#include "spray/tune/rig_b_analysis.hpp"
#include "synthetic_records.hpp"

namespace {

using namespace spray::tune;

RigBAnalysisParams params() {
  RigBAnalysisParams p;
  p.filters.notch_hz = 5.0;
  p.filters.lowpass_hz = 2.0;
  return p;
}

TEST(TuneRigBReactionStep, RecoversTheFopdt) {
  const Segment s = test::synth_fopdt_step(-0.2, 1.5, 0.6, 40.0, 50.0, 12.9, 3.0, 15.0, 1);
  const auto r = analyze_reaction_step(s, params());
  EXPECT_NEAR(r.fit.model.k, -0.2, 0.01);
  EXPECT_NEAR(r.fit.model.delay_s, 0.6, 0.08);
  EXPECT_NEAR(r.fit.model.tau_s, 1.5, 0.1);
  EXPECT_NEAR(r.fit.model.delay_s + r.fit.model.tau_s, 2.1, 0.05);  // the 63 % time: method-free
  EXPECT_NEAR(r.p_from_bar, 12.9, 0.02);
  EXPECT_NEAR(r.p_to_bar, 10.9, 0.02);
  // 000 Table 1, PI: Kp = 0.9 τ/(k t_r), Ti = 3.33 t_r; negative k, negative Kp.
  EXPECT_NEAR(r.pi.kp, 0.9 * r.fit.model.tau_s / (r.fit.model.k * r.fit.model.delay_s), 1e-9);
  EXPECT_LT(r.pi.kp, 0.0);
  EXPECT_NEAR(r.pi.ti_s, 3.33 * r.fit.model.delay_s, 1e-9);
}

TEST(TuneRigBReactionStep, RefusesAFlatRecord) {
  Segment s = test::synth_fopdt_step(0.0, 1.5, 0.6, 40.0, 50.0, 6.1, 3.0, 15.0, 1);
  EXPECT_THROW(analyze_reaction_step(s, params()), std::invalid_argument);
}

TEST(TuneRigBBands, MeanOfTheStepsInTheBand) {
  std::vector<ReactionStep> steps;
  auto add = [&](int dir, double p_from, double p_to, double k, double tau, double tr) {
    ReactionStep r;
    r.direction = dir;
    r.p_from_bar = p_from;
    r.p_to_bar = p_to;
    r.fit.model = {k, tau, tr};
    steps.push_back(r);
  };
  add(1, 14.6, 12.9, -0.17, 1.6, 1.2);
  add(1, 10.5, 8.2, -0.23, 1.4, 1.3);
  add(1, 7.0, 6.5, -0.05, 1.3, 1.4);
  add(-1, 6.4, 7.0, -0.06, 1.4, 1.6);  // other direction: not counted
  const std::vector<std::pair<double, double>> bands{{14.0, 7.0}, {7.0, 6.0}};
  const auto b = tune_bands(steps, 1, bands, 1.0);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].steps.size(), 2u);  // 13.75 and 9.35 bar mid pressures
  EXPECT_NEAR(b[0].model.k, -0.20, 1e-9);
  EXPECT_NEAR(b[0].model.tau_s, 1.5, 1e-9);
  EXPECT_NEAR(b[0].pi.kp, 0.9 * 1.5 / (-0.20 * 1.25), 1e-9);
  EXPECT_EQ(b[1].steps.size(), 1u);
  EXPECT_FALSE(b[1].borrowed);
  // Detuned: Kp scaled, Ti not.
  const auto half = tune_bands(steps, 1, bands, 0.5);
  EXPECT_NEAR(half[0].pi.kp, 0.5 * b[0].pi.kp, 1e-9);
  EXPECT_NEAR(half[0].pi.ti_s, b[0].pi.ti_s, 1e-9);
  // A band with no step borrows the nearest.
  const std::vector<std::pair<double, double>> three{{16.0, 15.0}, {14.0, 7.0}, {7.0, 6.0}};
  const auto c = tune_bands(steps, 1, three, 1.0);
  EXPECT_TRUE(c[0].borrowed);
  EXPECT_EQ(c[0].steps.front(), 0u);
  EXPECT_THROW(tune_bands({}, 1, bands, 1.0), std::invalid_argument);
}

}  // namespace
