#include "spray/control/valve_gain_estimator.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace {

using spray::control::ValveGainEstimator;
using spray::control::ValveGainEstimatorParams;

constexpr double kDt = 1e-3;
constexpr double kKm = 1.71;

ValveGainEstimatorParams enabled() {
  ValveGainEstimatorParams p;
  p.enabled = true;
  return p;
}

// A valve of gain k_true with a pure delay, driven by f for drive_s after rest_s of rest, then at
// rest again for long enough to read the move's end. Returns the angle reached.
double move(ValveGainEstimator& e, double x0, double k_true, double f, double drive_s,
            double delay_s = 0.15, double rest_s = 0.5, int nozzles = 12) {
  double x = x0;
  const int n_rest = static_cast<int>(rest_s / kDt), n_drive = static_cast<int>(drive_s / kDt);
  const int n_delay = static_cast<int>(delay_s / kDt);
  std::vector<double> hist(n_delay + 1, x0);  // x(t − h) is what the pressure shows
  auto tick = [&](double fv) {
    x += k_true * fv * kDt;
    hist.push_back(x);
    e.update(fv, hist[hist.size() - 1 - n_delay], nozzles, kDt);
  };
  for (int i = 0; i < n_rest; ++i) tick(0.0);
  for (int i = 0; i < n_drive; ++i) tick(f);
  for (int i = 0; i < n_rest; ++i) tick(0.0);
  return x;
}

TEST(ValveGainEstimator, MeasuresTheRigGainFromOneWholeMove) {
  ValveGainEstimator e(enabled(), kKm);
  EXPECT_DOUBLE_EQ(e.gain_scale(), 1.0);
  EXPECT_DOUBLE_EQ(e.observer_scale(), 1.10);  // cautious until a move is measured
  move(e, 70.0, 1.15 * kKm, 9.28, 0.2);
  EXPECT_EQ(e.moves_measured(), 1);
  EXPECT_NEAR(e.gain_scale(), 1.15, 0.01);
  EXPECT_NEAR(e.observer_scale(), 1.15, 0.01);  // no caution once measured
}

TEST(ValveGainEstimator, DelayDoesNotBiasTheRatio) {
  for (double delay : {0.075, 0.1, 0.25}) {
    ValveGainEstimator e(enabled(), kKm);
    move(e, 70.0, 0.85 * kKm, -6.0, 0.3, delay);
    EXPECT_NEAR(e.gain_scale(), 0.85, 0.01) << "delay " << delay;
  }
}

TEST(ValveGainEstimator, BlendsLaterMovesAndStaysWithinItsLimit) {
  auto p = enabled();
  p.limit_frac = 0.2;
  ValveGainEstimator e(p, kKm);
  move(e, 70.0, 1.1 * kKm, 9.0, 0.2);
  move(e, 73.0, 1.3 * kKm, -9.0, 0.2);
  EXPECT_EQ(e.moves_measured(), 2);
  EXPECT_GT(e.gain_scale(), 1.1);
  EXPECT_LE(e.gain_scale(), 1.2 + 1e-12);
}

TEST(ValveGainEstimator, IgnoresShortMovesNozzleChangesAndImplausibleRatios) {
  ValveGainEstimator e(enabled(), kKm);
  move(e, 70.0, kKm, 3.0, 0.1);  // 0.5° predicted: below min_travel_deg
  EXPECT_EQ(e.moves_measured(), 0);
  move(e, 70.0, 0.0, 9.0, 0.3);  // a stuck valve is not a gain: ratio 0
  EXPECT_EQ(e.moves_measured(), 0);
  // The nozzle count changes in the middle of a move.
  double x = 70.0;
  for (int i = 0; i < 500; ++i) e.update(0.0, x, 12, kDt);
  for (int i = 0; i < 200; ++i) { x += kKm * 9.0 * kDt; e.update(9.0, x, i < 100 ? 12 : 6, kDt); }
  for (int i = 0; i < 500; ++i) e.update(0.0, x, 6, kDt);
  EXPECT_EQ(e.moves_measured(), 0);
  EXPECT_DOUBLE_EQ(e.gain_scale(), 1.0);
}

TEST(ValveGainEstimator, AMoveThatStartsBeforeTheValveSettledIsNotUsed) {
  ValveGainEstimator e(enabled(), kKm);
  move(e, 70.0, 1.2 * kKm, 9.0, 0.2, 0.15, /*rest_s=*/0.1);  // start read 0.1 s after restart
  EXPECT_EQ(e.moves_measured(), 0);
}

TEST(ValveGainEstimator, RestartKeepsTheEstimate) {
  ValveGainEstimator e(enabled(), kKm);
  move(e, 70.0, 1.2 * kKm, 9.0, 0.2);
  e.restart();
  EXPECT_NEAR(e.gain_scale(), 1.2, 0.01);
}

TEST(ValveGainEstimator, DisabledIsTheFixedGainOfThePaper) {
  ValveGainEstimator e(ValveGainEstimatorParams{}, kKm);
  move(e, 70.0, 1.2 * kKm, 9.0, 0.2);
  EXPECT_DOUBLE_EQ(e.gain_scale(), 1.0);
  EXPECT_DOUBLE_EQ(e.observer_scale(), 1.0);
}

TEST(ValveGainEstimator, RejectsBadParameters) {
  auto p = enabled();
  p.blend = 0.0;
  EXPECT_THROW(ValveGainEstimator(p, kKm), std::invalid_argument);
  EXPECT_THROW(ValveGainEstimator(enabled(), 0.0), std::invalid_argument);
}

}  // namespace
