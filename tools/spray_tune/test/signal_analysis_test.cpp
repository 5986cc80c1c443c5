// Signal helpers on synthetic data: the zero-phase filter does not delay a ramp, the onset fit
// finds a kink where a bare threshold is late, the line fit is exact on a line.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "spray/tune/signal_analysis.hpp"
#include "synthetic_records.hpp"

namespace {

using namespace spray::tune;

TEST(TuneFitLine, ExactOnALine) {
  std::vector<double> t, y;
  for (int i = 0; i < 50; ++i) {
    t.push_back(100.0 + 0.01 * i);
    y.push_back(3.0 - 2.0 * t.back());
  }
  const auto f = fit_line(t, y, 0, t.size());
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->slope, -2.0, 1e-9);
  EXPECT_NEAR(f->at(100.2), 3.0 - 200.4, 1e-9);
  EXPECT_FALSE(fit_line(t, y, 3, 4));
}

TEST(TuneZeroPhaseFilter, RemovesTheRippleWithoutDelayingARamp) {
  const auto params = test::rig_a_filters();
  std::vector<double> t, clean, noisy;
  for (int i = 0; i < 3000; ++i) {
    const double ti = i * 1e-3;
    t.push_back(ti);
    clean.push_back(ti < 1.0 ? 2.0 : 2.0 + 3.0 * (ti - 1.0));
    noisy.push_back(clean.back() + 0.3 * std::sin(2 * std::numbers::pi * 23.0 * ti));
  }
  const auto z = zero_phase_filter(noisy, params);
  // On the ramp, far from its corner: no lag (a causal 8 Hz Butterworth lags ~28 ms = 0.08 bar).
  for (int i = 1500; i < 2900; i += 100) EXPECT_NEAR(z[static_cast<std::size_t>(i)], clean[static_cast<std::size_t>(i)], 0.01) << i;
  spray::control::PressureFilterChain causal(params);
  causal.reset(noisy.front());
  double c = 0;
  for (int i = 0; i <= 2000; ++i) c = causal.step(noisy[static_cast<std::size_t>(i)]);
  EXPECT_LT(c, clean[2000] - 0.05);  // the causal chain does lag: the reason for the zero-phase pass
}

TEST(TuneFindOnset, BackExtrapolatesTheDepartureToItsStart) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 0.005);
  std::vector<double> t, y;
  const double t_kink = 1.237;
  for (int i = 0; i < 2000; ++i) {
    const double ti = i * 1e-3;
    t.push_back(ti);
    y.push_back(5.0 - (ti > t_kink ? 2.0 * (ti - t_kink) : 0.0) + n(rng));
  }
  OnsetParams p;
  p.min_threshold = 0.02;
  p.fit_hi = 0.5;
  const auto o = find_onset(t, y, 1.0, -1, p);
  ASSERT_TRUE(o);
  EXPECT_NEAR(o->t_onset_s, t_kink, 0.005);
  EXPECT_NEAR(o->slope_per_s, -2.0, 0.05);
  EXPECT_GT(o->t_detect_s, t_kink + 0.008);  // a threshold alone is late by threshold/slope
  EXPECT_FALSE(find_onset(t, y, 1.0, +1, p));  // it went down, not up
}

TEST(TuneRestStats, NeedsSamples) {
  const std::vector<double> t{0, 1, 2}, y{1, 2, 3};
  EXPECT_THROW(rest_stats(t, y, 0, 3), std::invalid_argument);
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(median({4, 1, 2, 3}), 2.5);
}

}  // namespace
