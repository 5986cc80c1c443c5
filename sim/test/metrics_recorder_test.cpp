#include "spray/sim/metrics_recorder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;

// Feeds samples t = dt, 2dt, ... T with the given set point and true pressure.
MetricsReport run(double duration_s, const std::function<double(double)>& p_set,
                  const std::function<double(double)>& p_true, MetricsOptions opt = {}) {
  MetricsRecorder rec(duration_s, kDt, opt);
  const int n = static_cast<int>(std::lround(duration_s / kDt));
  for (int i = 1; i <= n; ++i) {
    const double t = i * kDt;
    MetricsSample s;
    s.t_s = t;
    s.p_set_bar = p_set(t);
    s.p_true_bar = p_true(t);
    s.target_rate_l_per_ha = NAN;
    EXPECT_EQ(rec.record(s), RecordStatus::Ok);
  }
  return rec.report();
}

TEST(MetricsRecorder, FirstOrderStepHasTheKnownSettlingTime) {
  // Set point 2 → 4 bar at t = 5 s; the pressure follows with τ = 0.5 s and no delay.
  const double tau = 0.5;
  auto set = [](double t) { return t <= 5.0 ? 2.0 : 4.0; };
  auto p = [&](double t) { return t <= 5.0 ? 2.0 : 4.0 - 2.0 * std::exp(-(t - 5.0) / tau); };
  const MetricsReport r = run(10.0, set, p);
  ASSERT_EQ(r.steps.size(), 2U);
  const StepFigures& s = r.steps[1];
  EXPECT_NEAR(s.t_start_s, 5.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.from_bar, 2.0);
  EXPECT_DOUBLE_EQ(s.to_bar, 4.0);
  // 2·e^{−t/τ} ≤ 0.02·4 → t = τ·ln(25) = 1.609 s
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_NEAR(*s.settling_time_s, tau * std::log(25.0), 1.5 * kDt);
  EXPECT_DOUBLE_EQ(s.overshoot_pct, 0.0);
  // Steady state over [8, 10] s: mean of 2e^{−(t−5)/τ}/4 ≈ (τ/2)/2·(e^{−6}−e^{−10}) ·100 %
  const double expected = 100.0 * 0.5 * tau * (std::exp(-6.0) - std::exp(-10.0)) / 2.0;
  EXPECT_NEAR(s.steady_state_error_pct, expected, 0.01 * expected + 1e-4);
  // IAE = ∫ 2e^{−t/τ} dt = 2τ over the step
  EXPECT_NEAR(r.iae_bar_s, 2.0 * tau, 0.01);
  // L2 = √(∫4e^{−2t/τ}dt / 10 s) = √(2τ·(1/10))... ∫ = 4·τ/2 = τ·2
  EXPECT_NEAR(r.l2_bar, std::sqrt(2.0 * tau / 10.0), 0.005);
  // The first segment (already at its set point) settled at once
  EXPECT_DOUBLE_EQ(*r.steps[0].settling_time_s, 0.0);
}

TEST(MetricsRecorder, OvershootInPercentOfStepSizeBothDirections) {
  // Up 2 → 4, peaking at 4.4: 20 %; down 4 → 3, dipping to 2.9: 10 %.
  auto set = [](double t) { return t <= 1.0 ? 2.0 : (t <= 5.0 ? 4.0 : 3.0); };
  auto p = [](double t) {
    if (t <= 1.0) return 2.0;
    if (t <= 5.0) return t < 2.0 ? 4.4 : 4.0;
    return t < 6.0 ? 2.9 : 3.0;
  };
  const MetricsReport r = run(9.0, set, p);
  ASSERT_EQ(r.steps.size(), 3U);
  EXPECT_NEAR(r.steps[1].overshoot_pct, 20.0, 1e-9);
  EXPECT_NEAR(r.steps[2].overshoot_pct, 10.0, 1e-9);
  EXPECT_NEAR(*r.steps[1].settling_time_s, 1.0, 1.5 * kDt);  // back in the band at t = 2 s
  EXPECT_DOUBLE_EQ(r.steps[2].from_bar, 4.0);
}

TEST(MetricsRecorder, NeverSettlingIsEmptyAndSteadyErrorIsMeasured) {
  // ±5 % oscillation around 5 bar never stays within ±2 % (ends at a crest, out of the band)
  auto set = [](double) { return 5.0; };
  auto p = [](double t) { return 5.0 + 0.25 * std::sin(2.0 * M_PI * t); };
  const MetricsReport r = run(10.25, set, p);
  ASSERT_EQ(r.steps.size(), 1U);
  EXPECT_FALSE(r.steps[0].settling_time_s.has_value());
  // mean |0.05 sin| = 0.05·2/π
  EXPECT_NEAR(r.steps[0].steady_state_error_pct, 100.0 * 0.05 * 2.0 / M_PI, 0.02);
}

TEST(MetricsRecorder, ConstantErrorIaeAndL2) {
  const MetricsReport r = run(10.0, [](double) { return 3.0; }, [](double) { return 2.5; });
  EXPECT_NEAR(r.iae_bar_s, 5.0, 1e-9);
  EXPECT_NEAR(r.l2_bar, 0.5, 1e-12);
  EXPECT_NEAR(r.steps[0].steady_state_error_pct, 100.0 / 6.0, 1e-9);
  EXPECT_FALSE(r.dose_error_pct.has_value());  // no rate target: not applicable
}

TEST(MetricsRecorder, SmallChangesAndMissingSetPointsDoNotMakeSteps) {
  auto set = [](double t) {
    if (t > 4.0 && t <= 5.0) return std::nan("");  // e.g. spraying off
    return 3.0 + 0.01 * t;                          // a slow ramp: changes < threshold
  };
  const MetricsReport r = run(8.0, set, [](double) { return 3.0; });
  ASSERT_EQ(r.steps.size(), 2U);
  EXPECT_NEAR(r.steps[0].t_end_s, 4.0, 1e-9);
  EXPECT_NEAR(r.steps[1].t_start_s, 5.0, 1e-9);
  // IAE only where a set point exists: ∫0.01 t over [0,4] ∪ [5,8]
  EXPECT_NEAR(r.iae_bar_s, 0.005 * (16.0 + 64.0 - 25.0), 1e-3);
}

MetricsSample dose_sample(double t, double q_lpm, int nozzles) {
  MetricsSample s;
  s.t_s = t;
  s.p_set_bar = 3.0;
  s.p_true_bar = 3.0;
  s.spraying = true;
  s.open_nozzles = nozzles;
  s.nozzle_flow_lpm = q_lpm;
  s.speed_mps = 2.0;
  s.target_rate_l_per_ha = 200.0;
  s.nozzle_spacing_m = 0.5;
  return s;
}

TEST(MetricsRecorder, DoseErrorAndOnRateDistance) {
  // 200 L/ha at 2 m/s, 0.5 m: 1.2 L/min per nozzle (rigs.md example)
  MetricsRecorder exact(10.0, kDt), high(10.0, kDt), half(10.0, kDt);
  for (int i = 1; i <= 10000; ++i) {
    const double t = i * kDt;
    exact.record(dose_sample(t, 1.2, 12));
    high.record(dose_sample(t, 1.32, 12));  // +10 %
    half.record(dose_sample(t, t <= 5.0 ? 1.2 : 1.32, t <= 5.0 ? 12 : 6));
  }
  const MetricsReport e = exact.report(), h = high.report(), m = half.report();
  EXPECT_NEAR(*e.dose_error_pct, 0.0, 1e-9);
  EXPECT_NEAR(*e.on_rate_distance_pct, 100.0, 1e-9);
  EXPECT_NEAR(e.applied_volume_l, 12 * 1.2 * 10.0 / 60.0, 1e-9);
  EXPECT_NEAR(e.target_volume_l, 200.0 * (2.0 * 10.0 * 12 * 0.5) / 1e4, 1e-9);
  EXPECT_NEAR(e.sprayed_distance_m, 20.0, 1e-9);
  EXPECT_NEAR(*h.dose_error_pct, 10.0, 1e-9);
  EXPECT_NEAR(*h.on_rate_distance_pct, 0.0, 1e-9);
  // Second half with 6 nozzles 10 % high: target and applied both scale with the open sections
  EXPECT_NEAR(*m.on_rate_distance_pct, 50.0, 0.1);
  EXPECT_NEAR(*m.dose_error_pct, 100.0 * (12 * 1.2 * 5 + 6 * 1.32 * 5 - 18 * 1.2 * 5) / (18 * 1.2 * 5), 0.01);
}

TEST(MetricsRecorder, SprayingOffOrStandingStillCounts) {
  MetricsRecorder rec(2.0, kDt);
  for (int i = 1; i <= 2000; ++i) {
    MetricsSample s = dose_sample(i * kDt, 1.2, 12);
    if (i > 1000) s.speed_mps = 0.0;  // spraying while standing: all waste
    rec.record(s);
  }
  MetricsSample off = dose_sample(2.001, 5.0, 12);
  off.spraying = false;
  rec.record(off);  // ignored for dose
  const MetricsReport r = rec.report();
  EXPECT_NEAR(*r.dose_error_pct, 100.0, 0.1);
  EXPECT_NEAR(*r.on_rate_distance_pct, 100.0, 1e-9);
  EXPECT_NEAR(r.sprayed_distance_m, 2.0, 1e-9);
}

TEST(MetricsRecorder, RejectsBadSamplesAndTruncatesWithoutAllocating) {
  MetricsRecorder rec(0.01, kDt);
  const std::size_t cap = rec.capacity();
  MetricsSample s = dose_sample(0.001, 1.2, 12);
  EXPECT_EQ(rec.record(s), RecordStatus::Ok);
  s.t_s = 0.0005;
  EXPECT_EQ(rec.record(s), RecordStatus::Rejected);  // backwards
  s.t_s = NAN;
  EXPECT_EQ(rec.record(s), RecordStatus::Rejected);
  RecordStatus last = RecordStatus::Ok;
  for (std::size_t i = 2; i < cap + 10; ++i) {
    s = dose_sample(static_cast<double>(i) * kDt, 1.2, 12);
    last = rec.record(s);
  }
  EXPECT_EQ(last, RecordStatus::Truncated);
  EXPECT_EQ(rec.capacity(), cap);
  const MetricsReport r = rec.report();
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.samples, cap);
  EXPECT_NEAR(r.sprayed_distance_m, 2.0 * static_cast<double>(cap + 9) * kDt, 1e-9);  // integrals go on
  EXPECT_THROW(MetricsRecorder(0.0, kDt), std::invalid_argument);
  EXPECT_THROW(MetricsRecorder(1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
