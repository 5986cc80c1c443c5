#include "spray/sim/vehicle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;

TEST(SpeedProfile, PiecewiseLinearHeldAtTheEnds) {
  const std::vector<SpeedPoint> p{{0.0, 0.0}, {3.0, 2.0}, {5.0, 2.0}, {6.0, 1.0}};
  EXPECT_DOUBLE_EQ(speed_at_mps(p, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(speed_at_mps(p, 1.5), 1.0);
  EXPECT_DOUBLE_EQ(speed_at_mps(p, 4.0), 2.0);
  EXPECT_DOUBLE_EQ(speed_at_mps(p, 5.5), 1.5);
  EXPECT_DOUBLE_EQ(speed_at_mps(p, 100.0), 1.0);
  EXPECT_DOUBLE_EQ(speed_at_mps({}, 1.0), 0.0);
}

TEST(Vehicle, IntegratesDistanceExactlyOnRamps) {
  Vehicle v({{0.0, 0.0}, {3.0, 2.0}, {10.0, 2.0}}, VehicleParams{});
  for (int i = 0; i < 3000; ++i) v.step(kDt);
  EXPECT_NEAR(v.distance_m(), 3.0, 1e-9);  // ½·3 s·2 m/s
  EXPECT_NEAR(v.true_speed_mps(), 2.0, 1e-12);
  for (int i = 0; i < 2000; ++i) v.step(kDt);
  EXPECT_NEAR(v.distance_m(), 7.0, 1e-9);
  EXPECT_DOUBLE_EQ(v.wheel_speed_mps(), v.true_speed_mps());  // no soil noise configured
  EXPECT_NEAR(v.wheel_distance_m(), v.distance_m(), 1e-12);
}

TEST(Vehicle, SoilNoiseIsBoundedOnlyOnTheWheelAndSeeded) {
  VehicleParams p;
  p.soil_noise_mps = 0.1;
  p.seed = 9;
  Vehicle a({{0.0, 2.0}}, p), b({{0.0, 2.0}}, p);
  double max_dev = 0.0, sum = 0.0;
  const int n = 60000;
  for (int i = 0; i < n; ++i) {
    a.step(kDt);
    b.step(kDt);
    ASSERT_EQ(a.wheel_speed_mps(), b.wheel_speed_mps());
    ASSERT_DOUBLE_EQ(a.true_speed_mps(), 2.0);
    const double d = a.wheel_speed_mps() - 2.0;
    max_dev = std::max(max_dev, std::abs(d));
    sum += d;
  }
  EXPECT_LE(max_dev, 0.1 + 1e-12);
  EXPECT_GT(max_dev, 0.05);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(a.distance_m(), 120.0, 1e-6);
  EXPECT_NE(a.wheel_distance_m(), a.distance_m());
}

TEST(Vehicle, AtRestTheWheelReadsZeroAndReverseIsADirection) {
  VehicleParams p;
  p.soil_noise_mps = 0.1;
  Vehicle v({{0.0, 0.0}, {1.0, 0.0}, {2.0, -1.0}}, p);
  for (int i = 0; i < 500; ++i) {
    v.step(kDt);
    ASSERT_DOUBLE_EQ(v.wheel_speed_mps(), 0.0);
  }
  EXPECT_EQ(v.direction(), Direction::Forward);
  for (int i = 0; i < 1500; ++i) v.step(kDt);
  EXPECT_EQ(v.direction(), Direction::Reverse);
  EXPECT_NEAR(v.true_speed_mps(), 1.0, 1e-9);
  EXPECT_NEAR(v.distance_m(), 0.5, 1e-9);  // distance travelled counts reverse too
}

TEST(Vehicle, RejectsBadInput) {
  EXPECT_THROW(Vehicle({{1.0, 0.0}, {1.0, 2.0}}, VehicleParams{}), std::invalid_argument);
  VehicleParams p;
  p.soil_noise_mps = -0.1;
  EXPECT_THROW(Vehicle({{0.0, 0.0}}, p), std::invalid_argument);
  Vehicle v({{0.0, 1.0}}, VehicleParams{});
  v.step(-1.0);
  v.step(NAN);
  EXPECT_DOUBLE_EQ(v.time_s(), 0.0);
}

}  // namespace
}  // namespace spray::sim
