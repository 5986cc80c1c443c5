#include "spray/control/delayed_state_observer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

using spray::control::dead_zone_v;
using spray::control::DelayedStateObserver;
using spray::control::DelayedStateObserverParams;

TEST(DeadZone, MatchesEq2) {
  EXPECT_DOUBLE_EQ(dead_zone_v(2.9, 2.72, 3.0), 0.0);
  EXPECT_DOUBLE_EQ(dead_zone_v(-2.9, 2.72, 3.0), 0.0);
  EXPECT_NEAR(dead_zone_v(3.0, 2.72, 3.0), 0.28, 1e-12);
  EXPECT_NEAR(dead_zone_v(12.0, 2.72, 3.0), 9.28, 1e-12);
  EXPECT_NEAR(dead_zone_v(-12.0, 2.72, 3.0), -9.28, 1e-12);
  EXPECT_DOUBLE_EQ(dead_zone_v(0.0, 2.72, 3.0), 0.0);
}

TEST(DelayedStateObserver, OpenLoopIntegratesThroughDeadZone) {
  DelayedStateObserverParams p;
  p.e_per_s = 0.0;
  DelayedStateObserver obs(p);
  obs.reset(70.0);
  for (int k = 0; k < 1000; ++k) obs.update(6.0, 70.0, 1e-3);
  EXPECT_NEAR(obs.x_hat_deg(), 70.0 + 1.71 * (6.0 - 2.72), 1e-9);
  for (int k = 0; k < 1000; ++k) obs.update(2.0, 70.0, 1e-3);  // inside the dead zone
  EXPECT_NEAR(obs.x_hat_deg(), 70.0 + 1.71 * (6.0 - 2.72), 1e-9);
}

TEST(DelayedStateObserver, ConvergesToAStillValve) {
  DelayedStateObserver obs(DelayedStateObserverParams{});
  obs.reset(68.0);
  for (int k = 0; k < 5000; ++k) obs.update(0.0, 70.0, 1e-3);
  EXPECT_NEAR(obs.x_hat_deg(), 70.0, 1e-3);
}

// With ĥ equal to the plant delay, x̂ predicts the *present* angle of a moving valve, not the
// delayed one it is fed.
TEST(DelayedStateObserver, PredictsPresentAngleWhenDelayIsKnown) {
  DelayedStateObserverParams p;
  p.h_hat_s = 0.1;
  DelayedStateObserver obs(p);
  const double h = 0.1, dt = 1e-3, u = 6.0;
  const auto n_delay = static_cast<std::size_t>(h / dt + 0.5);
  std::vector<double> x_hist;
  double x = 70.0;
  obs.reset(x);
  for (int k = 0; k < 3000; ++k) {
    x_hist.push_back(x);
    const double x_delayed = x_hist.size() > n_delay ? x_hist[x_hist.size() - 1 - n_delay] : x_hist.front();
    obs.update(u, x_delayed, dt);
    x += dt * 1.71 * dead_zone_v(u, 2.72, 3.0);
  }
  EXPECT_NEAR(obs.x_hat_deg(), x, 0.02);
  EXPECT_GT(std::fabs(x - x_hist[x_hist.size() - 1 - n_delay]), 0.5);  // the measurement lags
}

TEST(DelayedStateObserver, DelayEstimateFollowsMotorDirection) {
  DelayedStateObserverParams p;
  p.follow_direction = true;
  DelayedStateObserver obs(p);
  obs.reset(70.0);
  EXPECT_DOUBLE_EQ(obs.h_hat_now_s(), p.h_hat_s);
  obs.update(5.0, 70.0, 1e-3);
  EXPECT_EQ(obs.direction(), 1);
  EXPECT_DOUBLE_EQ(obs.h_hat_now_s(), 0.1);
  obs.update(-2.0, 70.0, 1e-3);  // in the dead zone: the motor does not turn, no switch
  EXPECT_EQ(obs.direction(), 1);
  obs.update(-5.0, 70.0, 1e-3);
  EXPECT_EQ(obs.direction(), -1);
  EXPECT_DOUBLE_EQ(obs.h_hat_now_s(), 0.2);
  p.follow_direction = false;
  DelayedStateObserver fixed(p);
  fixed.reset(70.0);
  fixed.update(-5.0, 70.0, 1e-3);
  EXPECT_DOUBLE_EQ(fixed.h_hat_now_s(), 0.15);
}

TEST(DelayedStateObserver, NonFiniteInputsAreSafe) {
  DelayedStateObserver obs(DelayedStateObserverParams{});
  obs.reset(70.0);
  obs.update(std::nan(""), std::nan(""), 1e-3);
  EXPECT_DOUBLE_EQ(obs.x_hat_deg(), 70.0);
  EXPECT_DOUBLE_EQ(obs.correction(std::nan("")), 0.0);
}

TEST(DelayedStateObserver, RejectsBadParameters) {
  DelayedStateObserverParams p;
  p.h_hat_s = 0.3;  // beyond h_max
  EXPECT_THROW(DelayedStateObserver{p}, std::invalid_argument);
  p = {};
  p.c1_v = 1.0;  // below c0
  EXPECT_THROW(DelayedStateObserver{p}, std::invalid_argument);
  p = {};
  p.k_m_deg_per_vs = 0.0;
  EXPECT_THROW(DelayedStateObserver{p}, std::invalid_argument);
}

// While the valve moves, a measurement just beyond the delay span (the pump's ripple) is not
// corrected; at rest the span is a point and the correction is 002's.
TEST(DelayedStateObserver, RippleMarginActsOnlyWhileMoving) {
  spray::control::DelayedStateObserverParams p;
  p.e_per_s = 3.0;
  p.h_hat_s = 0.1;
  p.h_max_s = 0.2;
  p.delay_uncertainty_frac = 0.25;
  p.ripple_margin_deg = 1.0;
  spray::control::DelayedStateObserver o(p);
  o.reset(70.0);
  EXPECT_DOUBLE_EQ(o.correction(70.5), 3.0 * 0.5);  // at rest: 002 eq. 3
  const double nan = std::numeric_limits<double>::quiet_NaN();  // open loop while moving
  for (int i = 0; i < 200; ++i) o.update(12.0, nan, 1e-3);     // at K_m·9.28 ≈ 15.9 °/s
  // The span over [0.075, 0.125] s ago is ≈ 0.8° wide: up to 0.8° beyond it is ripple.
  const double top = o.x_hat_deg() - 15.87 * 0.075;
  EXPECT_DOUBLE_EQ(o.correction(top + 0.5), 0.0);
  EXPECT_GT(o.correction(top + 2.0), 0.0);
}
