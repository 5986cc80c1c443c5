#include "spray/control/speed_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <vector>

using namespace spray::control;

TEST(SpeedFilter, StepResponseReachesOneTimeConstantAt63Percent) {
  SpeedFilter f({.time_constant_s = 0.5});
  f.update(0.0, 0.1);
  SpeedEstimate e{};
  for (int i = 0; i < 5; ++i) e = f.update(2.0, 0.1);  // 0.5 s of 100 ms frames
  EXPECT_NEAR(e.filtered_mps, 2.0 * (1.0 - std::exp(-1.0)), 1e-9);
}

TEST(SpeedFilter, SampleTimeAware_FramesOrCyclesGiveTheSameResult) {
  // Updating once per 100 ms frame, or every 1 ms with the frame held, is the same filter.
  SpeedFilter per_frame({.time_constant_s = 0.4});
  SpeedFilter per_cycle({.time_constant_s = 0.4});
  per_frame.update(1.0, 0.1);
  per_cycle.update(1.0, 0.001);
  const double frames[] = {1.5, 2.0, 1.8, 2.1, 2.0, 1.9};
  for (double v : frames) {
    per_frame.update(v, 0.1);
    for (int k = 0; k < 100; ++k) per_cycle.update(v, 0.001);
  }
  EXPECT_NEAR(per_frame.last().filtered_mps, per_cycle.last().filtered_mps, 1e-9);
}

TEST(SpeedFilter, AttenuatesSoilIrregularities) {
  SpeedFilter f({.time_constant_s = 1.0});
  f.reset(2.0);
  double max_dev = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double v = 2.0 + ((i % 2) != 0 ? 0.1 : -0.1);  // ±0.1 m/s frame to frame
    max_dev = std::fmax(max_dev, std::fabs(f.update(v, 0.1).speed_mps - 2.0));
  }
  EXPECT_LT(max_dev, 0.01);
}

TEST(SpeedFilter, ReferenceUsedOnlyInsideBand) {
  SpeedFilter f({.time_constant_s = 0.3, .use_reference_in_band = true, .reference_band_mps = 0.15});
  f.reset(2.0);
  auto e = f.update(2.08, 0.1, 2.0);
  EXPECT_TRUE(e.using_reference);
  EXPECT_DOUBLE_EQ(e.speed_mps, 2.0);
  for (int i = 0; i < 20; ++i) e = f.update(1.2, 0.1, 2.0);  // really slowed down: leave band
  EXPECT_FALSE(e.using_reference);
  EXPECT_NEAR(e.speed_mps, 1.2, 0.01);
  e = f.update(1.2, 0.1);  // no reference
  EXPECT_FALSE(e.using_reference);
}

TEST(SpeedFilter, BadInputsAreSafe) {
  SpeedFilter f({.time_constant_s = 0.5});
  f.reset(2.0);
  auto e = f.update(std::nan(""), 0.1);
  EXPECT_FALSE(e.measurement_valid);
  EXPECT_DOUBLE_EQ(e.speed_mps, 2.0);
  e = f.update(2.0, std::nan(""));  // bad dt: hold the state
  EXPECT_DOUBLE_EQ(e.speed_mps, 2.0);
  f.reset(0.0);
  e = f.update(-1.0, 10.0);
  EXPECT_DOUBLE_EQ(e.speed_mps, 0.0);
  EXPECT_THROW(SpeedFilter({.time_constant_s = -1.0}), std::invalid_argument);
}

TEST(SpeedFilter, LeadPreviewsARampAndIsIdleAtConstantSpeed) {
  // Ramp at 0.8 m/s² sampled every 1 ms: the low-pass lags by τ·a; a lead of τ + 0.2 s puts the
  // estimate 0.2 s ahead of the true speed once the slope estimate has settled.
  const double tau = 0.15, a = 0.8, dt = 1e-3;
  SpeedFilter plain({.time_constant_s = tau});
  SpeedFilter lead({.time_constant_s = tau, .lead_s = tau + 0.2, .accel_time_constant_s = 0.3});
  plain.reset(1.0);
  lead.reset(1.0);
  SpeedEstimate ep{}, el{};
  double v = 1.0;
  for (int i = 0; i < 3000; ++i) {
    v += a * dt;
    ep = plain.update(v, dt);
    el = lead.update(v, dt);
  }
  EXPECT_NEAR(ep.speed_mps, v - tau * a, 0.01);
  EXPECT_NEAR(el.accel_mps2, a, 0.01);
  EXPECT_NEAR(el.speed_mps, v + 0.2 * a, 0.01);
  for (int i = 0; i < 5000; ++i) el = lead.update(v, dt);  // constant again: the lead fades out
  EXPECT_NEAR(el.speed_mps, v, 0.01);
  SpeedFilter stop({.time_constant_s = 0.0, .lead_s = 1.0, .accel_time_constant_s = 0.0});
  stop.reset(0.5);
  EXPECT_GE(stop.update(0.0, 0.1).speed_mps, 0.0);  // braking hard never gives a negative speed
  EXPECT_THROW(SpeedFilter({.lead_s = -0.1}), std::invalid_argument);
  EXPECT_THROW(SpeedFilter({.accel_time_constant_s = std::nan("")}), std::invalid_argument);
}

namespace {
// Feeds a 100 ms frame, then predicts through the 1 ms cycles until the next one (as the loop does).
SpeedEstimate frame_then_cycles(SpeedFilter& f, double v) {
  SpeedEstimate e = f.update(v, 1e-3, std::nan(""), true);
  for (int k = 1; k < 100; ++k) e = f.update(v, 1e-3, std::nan(""), false);
  return e;
}
SpeedFilterParams kalman(double lead = 0.0) {
  SpeedFilterParams p;
  p.mode = SpeedFilterMode::Kalman;
  p.jerk_psd = 0.1;
  p.measurement_noise_mps = 0.05;
  p.lead_s = lead;
  return p;
}
}  // namespace

TEST(SpeedFilterKalman, TracksARampWithZeroSteadyStateLag) {
  // 0.8 m/s² ramp seen as 100 ms frames: after the transient the estimate is on the true speed
  // (a low-pass of τ = 0.15 s would lag by τ·a = 0.12 m/s), and â is the ramp's slope.
  SpeedFilter f(kalman());
  SpeedFilter lp({.time_constant_s = 0.15});
  double v = 1.0;
  SpeedEstimate e{}, el{};
  for (int i = 0; i < 50; ++i) {  // 5 s
    v += 0.08;
    e = f.update(v, 1e-3, std::nan(""), true);
    el = lp.update(v, 0.1);
    for (int k = 1; k < 100; ++k) e = f.update(v, 1e-3, std::nan(""), false);
  }
  // At the end of the last frame interval the true speed has moved on by 0.099 s·a.
  EXPECT_NEAR(e.filtered_mps, v + 0.099 * 0.8, 0.01);
  EXPECT_NEAR(e.accel_mps2, 0.8, 0.02);
  EXPECT_LT(el.filtered_mps, v - 0.05);  // the low-pass does lag
}

TEST(SpeedFilterKalman, LeadPreviewsPerDirectionAndDeadbandIgnoresSmallSlopes) {
  SpeedFilterParams p = kalman(0.1);
  p.lead_decel_s = 0.4;
  p.accel_deadband_mps2 = 0.2;
  SpeedFilter f(p);
  double v = 3.0;
  SpeedEstimate e{};
  for (int i = 0; i < 20; ++i) e = frame_then_cycles(f, v -= 0.09);  // −0.9 m/s², 3 → 1.2 m/s
  // (|â| − 0.2)·0.4 ahead of the filtered speed.
  EXPECT_NEAR(e.speed_mps - e.filtered_mps, -(std::fabs(e.accel_mps2) - 0.2) * 0.4, 1e-9);
  EXPECT_LT(e.speed_mps - e.filtered_mps, -0.2);
  SpeedFilter g(p);
  v = 1.0;
  for (int i = 0; i < 30; ++i) e = frame_then_cycles(g, v += 0.015);  // 0.15 m/s² < deadband
  EXPECT_DOUBLE_EQ(e.speed_mps, e.filtered_mps);
}

TEST(SpeedFilterKalman, PreviewTakesAnUpstreamAccelerationWhenGiven) {
  // A steady speed (the filter's own â = 0) with an upstream estimator's â of −0.9 m/s²: the
  // preview leads by that one, through the same decel lead and dead zone; NaN: the filter's own.
  SpeedFilterParams p = kalman(0.1);
  p.lead_decel_s = 0.4;
  p.accel_deadband_mps2 = 0.2;
  SpeedFilter f(p);
  SpeedEstimate e{};
  for (int i = 0; i < 30; ++i) e = f.update(2.0, 0.1, std::nan(""), true, -0.9);
  EXPECT_NEAR(e.accel_mps2, 0.0, 1e-6);
  EXPECT_NEAR(e.speed_mps - e.filtered_mps, -(0.9 - 0.2) * 0.4, 1e-9);
  e = f.update(2.0, 0.1, std::nan(""), true, 0.15);  // within the dead zone: no lead
  EXPECT_DOUBLE_EQ(e.speed_mps, e.filtered_mps);
  e = f.update(2.0, 0.1, std::nan(""), true);  // none given: the filter's own â (≈ 0)
  EXPECT_NEAR(e.speed_mps, e.filtered_mps, 1e-6);
}

TEST(SpeedFilterKalman, AttenuatesBoundedSoilNoise) {
  // ±0.1 m/s uniform draws every 0.2 s, linear in between (the field's soil noise), at 2 m/s.
  // This noise is correlated over 0.2 s, inside the band a ramp-tracking filter must pass, so the
  // attenuation is modest (≈ 17 % in rms at the frame); the test guards that it is attenuated,
  // never amplified, and stays bounded.
  SpeedFilter f(kalman());
  unsigned seed = 12345u;
  auto uniform = [&seed] {  // LCG: deterministic, no <random> distribution differences
    seed = seed * 1664525u + 1013904223u;
    return (static_cast<double>(seed >> 8) / 16777216.0) * 2.0 - 1.0;
  };
  double a = 0.1 * uniform(), b = 0.1 * uniform();
  double raw_sq = 0.0, est_sq = 0.0, est_max = 0.0;
  int n = 0;
  for (int i = 0; i < 600; ++i) {  // 60 s of frames
    if (i % 2 == 0 && i > 0) { a = b; b = 0.1 * uniform(); }
    const double noise = (i % 2 == 0) ? a : 0.5 * (a + b);
    const double err = f.update(2.0 + noise, 1e-3, std::nan(""), true).speed_mps - 2.0;
    for (int k = 1; k < 100; ++k) f.update(2.0 + noise, 1e-3, std::nan(""), false);
    if (i < 50) continue;  // initial transient
    raw_sq += noise * noise;
    est_sq += err * err;
    est_max = std::fmax(est_max, std::fabs(err));
    ++n;
  }
  const double raw_rms = std::sqrt(raw_sq / n), est_rms = std::sqrt(est_sq / n);
  EXPECT_LT(est_rms, 0.9 * raw_rms);
  EXPECT_LT(est_max, 0.12);  // bounded: at most 20 % past the noise bound (the a-state overshoots)
}

TEST(SpeedFilterKalman, HeldFramesAreNotReCountedAndBadInputIsRejected) {
  // Re-feeding the same frame every cycle as "fresh" would shrink the noise 1000×; with
  // fresh = false the prediction alone runs, so a constant speed stays put.
  SpeedFilter f(kalman());
  f.update(2.0, 1e-3, std::nan(""), true);
  SpeedEstimate e{};
  for (int k = 0; k < 1000; ++k) e = f.update(2.0, 1e-3, std::nan(""), false);
  EXPECT_DOUBLE_EQ(e.filtered_mps, 2.0);
  e = f.update(std::nan(""), 1e-3, std::nan(""), true);
  EXPECT_FALSE(e.measurement_valid);
  EXPECT_DOUBLE_EQ(e.speed_mps, 2.0);
  SpeedFilterParams bad = kalman();
  bad.measurement_noise_mps = 0.0;
  EXPECT_THROW(SpeedFilter{bad}, std::invalid_argument);
  bad = kalman();
  bad.jerk_psd = -1.0;
  EXPECT_THROW(SpeedFilter{bad}, std::invalid_argument);
  bad = kalman();
  bad.lead_decel_s = -0.1;
  EXPECT_THROW(SpeedFilter{bad}, std::invalid_argument);
}

namespace {

SpeedFilterParams two_models() {
  SpeedFilterParams p = kalman();
  p.accel_deadband_mps2 = 0.2;
  p.steady_q = 0.005;
  p.cusum_drift_sigma = 0.5;
  p.cusum_threshold_sigma = 3.0;
  p.steady_after_s = 0.5;
  return p;
}

// The field's soil noise: ±0.1 m/s uniform draws every 0.2 s, linear in between, on 100 ms
// frames; the filter runs every 1 ms with the last frame held. speed(t) is the true speed.
template <class Speed>
std::vector<double> run_frames(SpeedFilter& f, Speed speed, int frames, std::vector<bool>* ramp = nullptr) {
  unsigned seed = 4242u;
  auto uniform = [&seed] {
    seed = seed * 1664525u + 1013904223u;
    return (static_cast<double>(seed >> 8) / 16777216.0) * 2.0 - 1.0;
  };
  double a = 0.1 * uniform(), b = 0.1 * uniform();
  std::vector<double> out;
  for (int i = 0; i < frames; ++i) {
    if (i % 2 == 0 && i > 0) { a = b; b = 0.1 * uniform(); }
    const double v = speed(0.1 * i) + ((i % 2 == 0) ? a : 0.5 * (a + b));
    out.push_back(f.update(v, 1e-3, std::nan(""), true).speed_mps);
    for (int k = 1; k < 100; ++k) f.update(v, 1e-3, std::nan(""), false);
    if (ramp) ramp->push_back(f.last().ramp);
  }
  return out;
}

}  // namespace

// Two models: at a held speed the set point sees the random-walk filter, which has no
// acceleration state to be pushed around by the slip; the CUSUM rarely takes it for a ramp.
TEST(SpeedFilterTwoModels, AveragesTheSlipWhileTheSpeedHolds) {
  double ramp_share = 0.0;
  const auto rms = [&ramp_share](const SpeedFilterParams& p) {
    SpeedFilter f(p);
    std::vector<bool> ramp;
    const auto est = run_frames(f, [](double) { return 2.0; }, 600, &ramp);
    double sq = 0.0;
    int in_ramp = 0;
    for (std::size_t i = 50; i < est.size(); ++i) {
      sq += (est[i] - 2.0) * (est[i] - 2.0);
      in_ramp += ramp[i] ? 1 : 0;
    }
    ramp_share = static_cast<double>(in_ramp) / static_cast<double>(est.size() - 50);
    return std::sqrt(sq / static_cast<double>(est.size() - 50));
  };
  const double one = rms(kalman()), two = rms(two_models());
  std::printf("held 2 m/s with ±0.1 m/s slip: rms error %.4f m/s one filter, %.4f two models "
              "(%.0f %% of the time taken for a ramp)\n", one, two, 100.0 * ramp_share);
  EXPECT_LT(two, 0.85 * one);
  EXPECT_LT(ramp_share, 0.2);
}

// A ramp is seen within a few frames, followed without the slow filter's lag, and once it has
// ended the slow filter takes over again from where the ramp filter is.
TEST(SpeedFilterTwoModels, SeesARampAndReturnsToTheSlowFilterAfterIt) {
  SpeedFilter f(two_models());
  const auto speed = [](double t) { return t < 10.0 ? 2.8 : (t < 13.0 ? 2.8 - 0.8 * (t - 10.0) : 0.4); };
  std::vector<bool> ramp;
  const auto est = run_frames(f, speed, 200, &ramp);
  int first = -1;
  for (int i = 0; i < 200; ++i)
    if (ramp[i] && first < 0) first = i;
  ASSERT_GE(first, 100);      // not before the ramp (slip alone does not trip it)
  EXPECT_LE(first, 100 + 5);  // within 0.5 s of its start
  EXPECT_NEAR(est[125], speed(12.5), 0.15);  // on the ramp: no slow-filter lag
  EXPECT_FALSE(ramp[199]);    // 7 s after it ended: the slow filter again
  EXPECT_NEAR(est[199], 0.4, 0.06);
}

// The speed handed to the set point moves no faster than output_slew_mps2: the frame corrections
// and the switches between the two models, steps within one 1 ms cycle otherwise, become short
// ramps. The estimate is otherwise the same (a 0.9 m/s² ramp is followed as before).
TEST(SpeedFilterTwoModels, OutputSlewTurnsTheFrameStepsIntoRamps) {
  const auto speed = [](double t) { return t < 10.0 ? 2.8 : std::max(0.4, 2.8 - 0.9 * (t - 10.0)); };
  const auto run = [&speed](const SpeedFilterParams& p, double* max_step) {
    SpeedFilter f(p);
    unsigned seed = 4242u;
    auto uniform = [&seed] {
      seed = seed * 1664525u + 1013904223u;
      return (static_cast<double>(seed >> 8) / 16777216.0) * 2.0 - 1.0;
    };
    double a = 0.1 * uniform(), b = 0.1 * uniform(), prev = std::nan("");
    *max_step = 0.0;
    std::vector<double> out;
    for (int i = 0; i < 200; ++i) {
      if (i % 2 == 0 && i > 0) { a = b; b = 0.1 * uniform(); }
      const double v = speed(0.1 * i) + ((i % 2 == 0) ? a : 0.5 * (a + b));
      for (int k = 0; k < 100; ++k) {
        const double e = f.update(v, 1e-3, std::nan(""), k == 0).speed_mps;
        if (std::isfinite(prev)) *max_step = std::max(*max_step, std::fabs(e - prev));
        prev = e;
      }
      out.push_back(prev);
    }
    return out;
  };
  SpeedFilterParams p = two_models();
  p.play_mps = 0.06;
  double step_plain = 0.0, step_slew = 0.0;
  const auto plain = run(p, &step_plain);
  p.output_slew_mps2 = 8.0;
  const auto slewed = run(p, &step_slew);
  double worst = 0.0;
  for (std::size_t i = 0; i < plain.size(); ++i) worst = std::max(worst, std::fabs(plain[i] - slewed[i]));
  std::printf("largest 1-ms step of the output: %.4f m/s without, %.4f m/s with an 8 m/s² slew; "
              "largest difference at the frames %.4f m/s\n", step_plain, step_slew, worst);
  EXPECT_GT(step_plain, 0.02);  // the steps are there without it
  EXPECT_LE(step_slew, 8.0e-3 + 1e-12);
  EXPECT_LT(worst, 0.05);
  SpeedFilterParams bad = two_models();
  bad.output_slew_mps2 = -1.0;
  EXPECT_THROW(SpeedFilter{bad}, std::invalid_argument);
}

// While a ramp is under way the preview may use its own dead zone on â: with none, the whole
// lead·â (the soft dead zone of the held speed would take band·lead off it).
TEST(SpeedFilterTwoModels, RampDeadZoneOnlyOnARamp) {
  const auto speed = [](double t) { return t < 10.0 ? 2.0 : std::max(1.2, 2.0 - 0.4 * (t - 10.0)); };
  SpeedFilterParams p = two_models();
  p.lead_s = 0.1;
  p.lead_decel_s = 0.3;
  SpeedFilter soft(p);
  p.ramp_accel_deadband_mps2 = 0.0;
  SpeedFilter full(p);
  std::vector<bool> ramp;
  const auto est_soft = run_frames(soft, speed, 200);
  const auto est_full = run_frames(full, speed, 200, &ramp);
  // Before the ramp (the slow filter, no preview) both are the same.
  for (std::size_t i = 0; i < 100; ++i) {
    if (!ramp[i]) {
      EXPECT_DOUBLE_EQ(est_soft[i], est_full[i]) << "frame " << i;
    }
  }
  // Mid-ramp (t = 11.5 s): the full preview is further ahead, by about band·lead = 0.06 m/s.
  ASSERT_TRUE(ramp[115]);
  EXPECT_LT(est_full[115], est_soft[115] - 0.03);
  EXPECT_GT(est_full[115], est_soft[115] - 0.1);
  SpeedFilterParams bad = two_models();
  bad.ramp_accel_deadband_mps2 = -0.1;
  EXPECT_THROW(SpeedFilter{bad}, std::invalid_argument);
}
