// The wheel's slip and calibration (vehicle.hpp) and the radar/GNSS ground-speed sensor
// (ground_speed_sensor.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "spray/sim/ground_speed_sensor.hpp"
#include "spray/sim/vehicle.hpp"

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;
const std::vector<SpeedPoint> kSteady{{0.0, 2.0}};

TEST(WheelSlip, WithoutSlipTheWheelIsTodaysTruePlusSoilNoise) {
  VehicleParams p{};
  p.soil_noise_mps = 0.1;
  p.seed = 2024;
  VehicleParams q = p;
  q.slip_seed = 99;  // the slip's own stream: unused without slip
  Vehicle a(kSteady, p), b(kSteady, q);
  for (int i = 0; i < 5000; ++i) {
    a.step(kDt);
    b.step(kDt);
    ASSERT_EQ(a.wheel_speed_mps(), b.wheel_speed_mps());
  }
  EXPECT_EQ(a.slip(), 0.0);
}

TEST(WheelSlip, TheSoilNoiseIsTheSameWithOrWithoutSlip) {
  VehicleParams p{};
  p.soil_noise_mps = 0.1;
  VehicleParams s = p;
  s.slip_mean = 0.06;
  s.slip_spread = 0.03;
  s.wheel_calibration = 1.015;
  Vehicle a(kSteady, p), b(kSteady, s);
  for (int i = 0; i < 3000; ++i) {
    a.step(kDt);
    b.step(kDt);
    const double noise_a = a.wheel_speed_mps() - 2.0;
    const double noise_b = b.wheel_speed_mps() - 2.0 * (1.0 + b.slip()) * 1.015;
    ASSERT_NEAR(noise_a, noise_b, 1e-12);
  }
}

TEST(WheelSlip, MeanSpreadAndCorrelationLength) {
  VehicleParams p{};
  p.slip_mean = 0.06;
  p.slip_spread = 0.03;
  p.slip_correlation_m = 15.0;
  p.slip_seed = 5;
  Vehicle v(kSteady, p);
  double sum = 0.0, sq = 0.0, lag = 0.0, prev = 0.0;
  int n = 0;
  // 20 km at 2 m/s, sampled every metre (0.5 s)
  for (int k = 0; k < 20000; ++k) {
    for (int i = 0; i < 500; ++i) v.step(kDt);
    const double x = v.slip() - 0.06;
    sum += x;
    sq += x * x;
    if (k > 0) lag += x * prev;
    prev = x;
    ++n;
  }
  const double mean = sum / n, var = sq / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(std::sqrt(var), 0.03, 0.003);
  EXPECT_NEAR(lag / (n - 1) / var, std::exp(-1.0 / 15.0), 0.03);  // 1 m apart
}

TEST(WheelSlip, WetPatchSpinAndCalibration) {
  VehicleParams p{};
  p.slip_mean = 0.05;
  p.wheel_calibration = 1.02;
  p.wet_patches = {{10.0, 20.0, 0.12}};
  p.spins = {{12.0, 2.0, 0.30}};
  Vehicle v(kSteady, p);
  for (int i = 0; i < 2000; ++i) v.step(kDt);  // 4 m
  EXPECT_NEAR(v.wheel_speed_mps(), 2.0 * 1.05 * 1.02, 1e-9);
  for (int i = 0; i < 4000; ++i) v.step(kDt);  // 12 m: on the patch
  EXPECT_NEAR(v.slip(), 0.12, 1e-12);
  for (int i = 0; i < 7000; ++i) v.step(kDt);  // t = 13 s: spinning
  EXPECT_NEAR(v.slip(), 0.30, 1e-12);
  EXPECT_NEAR(v.wheel_speed_mps(), 2.0 * 1.30 * 1.02, 1e-9);
  for (int i = 0; i < 2000; ++i) v.step(kDt);  // t = 15 s, 30 m: back to the mean
  EXPECT_NEAR(v.slip(), 0.05, 1e-12);
  EXPECT_NEAR(v.wheel_distance_m() / v.distance_m(), 1.02 * (1.0 + 0.05 + (0.07 * 10 + 0.25 * 4) / 30.0),
              0.01);
}

TEST(WheelSlip, RejectsBadParameters) {
  VehicleParams p{};
  p.wheel_calibration = 0.0;
  EXPECT_THROW(Vehicle(kSteady, p), std::invalid_argument);
  p = {};
  p.slip_correlation_m = 0.0;
  EXPECT_THROW(Vehicle(kSteady, p), std::invalid_argument);
  p = {};
  p.wet_patches = {{20.0, 10.0, 0.1}};
  EXPECT_THROW(Vehicle(kSteady, p), std::invalid_argument);
}

TEST(GroundSpeedSensor, PeriodNoiseBiasAndDropouts) {
  GroundSensorParams p{};
  p.enabled = true;
  p.noise_frac = 0.003;
  p.bias_frac = -0.01;
  p.period_ms = 100;
  p.dropouts = {{5.0, 2.0}};
  GroundSpeedSensor s(p);
  int frames = 0, na = 0;
  double sum = 0.0, sq = 0.0;
  for (int k = 0; k <= 10000; ++k) {
    const double t = k * kDt;
    const GroundSensorFrame f = s.step(t, 2.0);
    if (!f.due) continue;
    ++frames;
    if (!f.available) {
      ++na;
      EXPECT_TRUE(t >= 5.0 && t < 7.0) << t;
      continue;
    }
    sum += f.speed_mps;
    sq += f.speed_mps * f.speed_mps;
  }
  EXPECT_EQ(frames, 101);  // 10 Hz over 10 s, the first at t = 0
  EXPECT_EQ(na, 20);
  const int n = frames - na;
  const double mean = sum / n;
  EXPECT_NEAR(mean, 2.0 * 0.99, 0.003);
  EXPECT_NEAR(std::sqrt(sq / n - mean * mean), 0.003 * 2.0 * 0.99, 0.0015);
}

TEST(GroundSpeedSensor, SilentDropoutSendsNothingAndDisabledNeverSends) {
  GroundSensorParams p{};
  p.enabled = true;
  p.dropout = DropoutKind::Silent;
  p.dropouts = {{0.0, 1.0}};
  GroundSpeedSensor s(p);
  for (int k = 0; k < 1000; ++k) EXPECT_FALSE(s.step(k * kDt, 2.0).due);
  GroundSpeedSensor off(GroundSensorParams{});
  for (int k = 0; k < 1000; ++k) EXPECT_FALSE(off.step(k * kDt, 2.0).due);
  p.latency_s = -1.0;
  EXPECT_THROW(GroundSpeedSensor{p}, std::invalid_argument);
}

TEST(GroundSpeedSensor, LatencyIsTheCallersTrueSpeedThen) {
  // The vehicle gives the speed latency_s ago (SimWorld: true_speed_at_mps(t − latency)).
  Vehicle v({{0.0, 0.0}, {10.0, 5.0}}, VehicleParams{});
  EXPECT_NEAR(v.true_speed_at_mps(4.0 - 0.15), 0.5 * 3.85, 1e-12);
}

}  // namespace
}  // namespace spray::sim
