#include "spray/sim/speed_figures.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace spray::sim {
namespace {

// 2 m/s for 10 s at 100 Hz; the wheel's true factor holds 1.05 until 4 s, then rises linearly to
// 1.07 at 6 s (the window 4-6 s), with a noisy wheel reading on top.
SpeedFiguresReport run(double noise_mps) {
  SpeedFigures f({{"radar_dropout", 4.0, 2.0}}, 1000);
  for (int k = 1; k <= 1000; ++k) {
    SpeedSample s{};
    s.t_s = k * 0.01;
    s.dt_s = 0.01;
    s.spraying = true;
    s.true_mps = 2.0;
    s.wheel_factor = s.t_s < 4.0 ? 1.05 : 1.05 + 0.01 * std::min(s.t_s - 4.0, 2.0);
    s.wheel_mps = 2.0 * s.wheel_factor + noise_mps * (k % 2 == 0 ? 1.0 : -1.0) * (k % 7);
    s.setpoint_mps = 2.0;
    s.nozzle_flow_lpm = 1.0;
    s.open_nozzles = 12;
    s.target_rate_lpha = 100.0;
    f.record(s);
  }
  return f.report();
}

TEST(SpeedFiguresTest, TheDropoutFloorIsTheTrueFactorsDriftFromTheWindowsStart) {
  const SpeedFiguresReport r = run(0.0);
  ASSERT_EQ(r.windows.size(), 1u);
  // Mean over the window 1.06 against 1.05 as it began.
  EXPECT_NEAR(r.windows[0].slip_drift_pct, 100.0 * (1.06 / 1.05 - 1.0), 0.02);
}

TEST(SpeedFiguresTest, TheFusedSpeedsErrorIsOverTheSprayingDistanceAndNaNWhenNotFused) {
  EXPECT_TRUE(std::isnan(run(0.0).fused_error_rms_pct));
  SpeedFigures f({}, 1000);
  for (int k = 1; k <= 1000; ++k) {
    SpeedSample s{};
    s.t_s = k * 0.01;
    s.dt_s = 0.01;
    s.spraying = true;
    s.true_mps = 2.0;
    s.wheel_mps = 2.1;
    s.setpoint_mps = 2.0;
    s.fused_mps = k <= 500 ? 2.04 : 2.0;  // 2 % high over half the distance
    f.record(s);
  }
  const SpeedFiguresReport r = f.report();
  EXPECT_NEAR(r.fused_error_mean_pct, 1.0, 1e-6);
  EXPECT_NEAR(r.fused_error_rms_pct, std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(r.fused_error_p95_pct, 2.0, 1e-5);
  EXPECT_NEAR(r.speed_error_rms_pct, 0.0, 1e-9);
}

TEST(SpeedFiguresTest, TheHeldEstimatesFloorIsTheTrueFactorsMeanAgainstTheEstimateAtTheStart) {
  EXPECT_TRUE(std::isnan(run(0.0).windows[0].held_estimate_error_pct));  // not fused
  SpeedFigures f({{"radar_dropout", 4.0, 2.0}}, 1000);
  for (int k = 1; k <= 1000; ++k) {
    SpeedSample s{};
    s.t_s = k * 0.01;
    s.dt_s = 0.01;
    s.true_mps = 2.0;
    s.wheel_factor = s.t_s < 4.0 ? 1.05 : 1.05 + 0.01 * std::min(s.t_s - 4.0, 2.0);
    // The estimate 1 % low as the window begins; what it does later does not count.
    s.fused_wheel_factor = s.t_s < 4.0 ? 1.04 : 0.9;
    s.wheel_factor_mean = 1.03;  // the slip model: mean 1.03, correlation length 4 m
    s.slip_correlation_m = 4.0;
    f.record(s);
  }
  const SpeedWindowReport w = f.report().windows[0];
  EXPECT_NEAR(w.held_estimate_error_pct, 100.0 * (1.06 / 1.04 - 1.0), 0.02);
  EXPECT_NEAR(w.slip_drift_pct, 100.0 * (1.06 / 1.05 - 1.0), 0.02);
  // The model's predictor from the exact 1.05 over the window's 4 m: 1.03 + 0.02·e^(−s/4),
  // mean 1.03 + 0.02·(1 − e^(−1)).
  EXPECT_NEAR(w.ou_predictor_floor_pct, 100.0 * (1.06 / (1.03 + 0.02 * (1.0 - std::exp(-1.0))) - 1.0), 0.03);
  EXPECT_TRUE(std::isnan(run(0.0).windows[0].ou_predictor_floor_pct));  // no slip model
  // f̂ 0.9 all through the window: the mean 1.06 against it.
  EXPECT_NEAR(w.estimate_error_pct, 100.0 * (1.06 / 0.9 - 1.0), 0.05);
  EXPECT_TRUE(std::isnan(run(0.0).windows[0].estimate_error_pct));  // not fused
}

TEST(SpeedFiguresTest, TheDropoutFloorDoesNotSeeTheWheelsSoilNoise) {
  EXPECT_NEAR(run(0.1).windows[0].slip_drift_pct, run(0.0).windows[0].slip_drift_pct, 1e-12);
}

}  // namespace
}  // namespace spray::sim
