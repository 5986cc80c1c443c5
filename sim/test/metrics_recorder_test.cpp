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

MetricsSample dose_sample(double t, double q_lpm, double nozzles) {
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

// benchmarks.md "actuator reversals" / "total variation": driven = |u| > c0; a reversal is a driven
// cycle of the other sign than the last driven one, however long the rest in between.
TEST(MetricsRecorder, ActuatorReversalsTotalVariationAndTravel) {
  MetricsOptions o;
  o.actuator_driven_threshold_v = 2.72;
  MetricsRecorder rec(4.0, kDt, o);
  // 0–2 s: +4 V / −4 V alternating every 10 ms (100 reversals/s), 2–4 s: ±2 V chatter inside the
  // dead zone (not driven, so no reversal, but total variation), then one reversal at 3.5 s.
  for (int i = 1; i <= 4000; ++i) {
    const double t = i * kDt;
    MetricsSample s = dose_sample(t, 1.2, 12);
    s.p_set_bar = t < 2.0 ? 3.0 : 4.0;  // two steps, for the windowed figure
    if (i <= 2000) {
      s.actuator_u_v = ((i - 1) / 10) % 2 ? -4.0 : 4.0;
    } else if (i == 3500) {
      s.actuator_u_v = 5.0;  // the last driven sign was −4 V (i = 2000): a reversal
    } else {
      s.actuator_u_v = i % 2 ? 2.0 : -2.0;
    }
    s.actuator_position = 70.0 + 0.001 * (i % 2);
    rec.record(s);
  }
  const MetricsReport r = rec.report();
  ASSERT_TRUE(r.actuator.recorded);
  EXPECT_NEAR(r.actuator.spraying_s, 4.0, 1e-9);
  EXPECT_EQ(r.actuator.reversals, 199U + 1U);
  EXPECT_NEAR(r.actuator.reversals_per_s, 200.0 / 4.0, 1e-9);
  // 0–2 s: 199 jumps of 8 V; at 2.001 s −4 → 2 (6 V); 2–4 s: 4 V per cycle except around 3.5 s.
  const double tv = 199 * 8.0 + 6.0 + 4.0 * 1997 + 3.0 + 3.0;
  EXPECT_NEAR(r.actuator.total_variation_v_per_s, tv / 4.0, 1e-6);
  ASSERT_TRUE(r.actuator.valve_travel_per_s.has_value());
  EXPECT_NEAR(*r.actuator.valve_travel_per_s, 3999 * 0.001 / 4.0, 1e-6);
  ASSERT_EQ(r.steps.size(), 2U);
  EXPECT_NEAR(r.steps[0].reversals_per_s_last_2s, 199.0 / 2.0, 0.6);
  EXPECT_NEAR(r.steps[1].reversals_per_s_last_2s, 1.0 / 2.0, 0.01);
}

// Reversals count while spraying, per second of spraying; total variation over the whole run.
TEST(MetricsRecorder, ReversalsOnlyWhileSprayingTotalVariationOverTheRun) {
  MetricsOptions o;
  o.actuator_driven_threshold_v = 1.0;
  MetricsRecorder rec(2.0, kDt, o);
  for (int i = 1; i <= 2000; ++i) {
    MetricsSample s = dose_sample(i * kDt, 1.2, 12);
    s.spraying = i > 1000;
    s.actuator_u_v = i % 2 ? 3.0 : -3.0;  // 6 V steps, a reversal every cycle
    rec.record(s);
  }
  const MetricsReport r = rec.report();
  EXPECT_NEAR(r.actuator.duration_s, 2.0, 1e-9);
  EXPECT_NEAR(r.actuator.spraying_s, 1.0, 1e-9);
  EXPECT_EQ(r.actuator.reversals, 1000U);
  EXPECT_NEAR(r.actuator.reversals_per_s, 1000.0, 1e-6);
  EXPECT_NEAR(r.actuator.total_variation_v_per_s, 1999 * 6.0 / 2.0, 1e-6);
  EXPECT_FALSE(r.actuator.valve_travel_per_s.has_value());  // no position recorded
}

TEST(MetricsRecorder, NoActuatorNoActuatorFigures) {
  MetricsRecorder rec(1.0, kDt);
  for (int i = 1; i <= 1000; ++i) rec.record(dose_sample(i * kDt, 1.2, 12));
  const MetricsReport r = rec.report();
  EXPECT_FALSE(r.actuator.recorded);
  EXPECT_TRUE(std::isnan(r.steps.at(0).reversals_per_s_last_2s));
}

// benchmarks.md "section change": peak |p − p_set|/p_set over [request − 0.5 s, request + 1.5 s],
// recovery = back within ±5 % for good, and how late the valves were commanded, in metres.
TEST(MetricsRecorder, SectionChangeFigures) {
  MetricsOptions o;
  o.section_requests = {{0.0, 0b1111}, {2.0, 0b0001}, {5.0, 0b1111}, {8.0, 0b1111}, {8.5, 0b0011}};
  MetricsRecorder rec(10.0, kDt, o);
  for (int i = 1; i <= 10000; ++i) {
    const double t = i * kDt;
    MetricsSample s = dose_sample(t, 1.2, 12);
    // Change 1 (2 s): commanded 0.1 s late; +40 % from 2.1 to 2.3 s, then +4 % (inside ±5 %).
    // A −6 % dip 0.4 s *before* the request counts toward the peak, not the recovery.
    // Change 2 (5 s): commanded at once; +10 % for 0.2 s. Change 3 (8.5 s): the run's end
    // leaves p outside the band.
    s.sections_commanded = t < 2.1 ? 0b1111 : t < 5.0 ? 0b0001 : t < 8.5 ? 0b1111 : 0b0011;
    double p = 3.0;
    if (t > 1.6 && t <= 1.7) p = 3.0 * 0.94;
    if (t > 2.1 && t <= 2.3) p = 3.0 * 1.4;
    if (t > 2.3 && t <= 3.0) p = 3.0 * 1.04;
    if (t > 5.0 && t <= 5.2) p = 3.3;
    if (t > 9.5) p = 3.6;
    s.p_true_bar = p;
    rec.record(s);
  }
  const MetricsReport r = rec.report();
  ASSERT_EQ(r.sections.size(), 3U);  // 8.0 s repeats the mask: not a change
  const auto& a = r.sections[0];
  EXPECT_DOUBLE_EQ(a.t_s, 2.0);
  EXPECT_EQ(a.from_mask, 0b1111U);
  EXPECT_EQ(a.to_mask, 0b0001U);
  EXPECT_NEAR(a.peak_deviation_pct, 40.0, 1e-9);
  ASSERT_TRUE(a.recovery_s.has_value());
  EXPECT_NEAR(*a.recovery_s, 0.301, 1.5e-3);  // ± one sample of rounding in t = i·dt
  ASSERT_TRUE(a.switch_offset_m.has_value());
  EXPECT_NEAR(*a.switch_offset_m, 0.1 * 2.0, 2.5e-3);  // 0.1 s at 2 m/s
  const auto& b = r.sections[1];
  EXPECT_NEAR(b.peak_deviation_pct, 10.0, 1e-9);
  EXPECT_NEAR(*b.recovery_s, 0.201, 1.5e-3);
  EXPECT_NEAR(*b.switch_offset_m, 0.0, 2.5e-3);
  const auto& c = r.sections[2];
  EXPECT_EQ(c.from_mask, 0b1111U);
  EXPECT_NEAR(c.peak_deviation_pct, 20.0, 1e-9);
  EXPECT_FALSE(c.recovery_s.has_value());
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
