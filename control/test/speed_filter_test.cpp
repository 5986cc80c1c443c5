#include "spray/control/speed_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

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
