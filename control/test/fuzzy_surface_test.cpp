#include "spray/control/fuzzy_surface.hpp"

#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

using namespace spray::control;

namespace {
const FuzzySurface& surface() {
  static const FuzzySurface s{};  // default grid: 201 × 221 over E ±10, EC ±11
  return s;
}
double max_diff(const FuzzyTuningOutputs& a, const FuzzyTuningOutputs& b) {
  return std::max({std::fabs(a.dkc - b.dkc), std::fabs(a.dti - b.dti), std::fabs(a.dtd - b.dtd)});
}
}  // namespace

TEST(FuzzySurface, DefaultGridCoversTheActiveSpan) {
  const auto& s = surface();
  EXPECT_EQ(s.n_e(), 201u);
  EXPECT_EQ(s.n_ec(), 221u);
  EXPECT_DOUBLE_EQ(s.node_e(0), -10.0);
  EXPECT_NEAR(s.node_e(200), 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.node_ec(0), -11.0);
  EXPECT_NEAR(s.node_ec(220), 11.0, 1e-12);
}

TEST(FuzzySurface, EqualsFuzzyliteAtGridNodes) {
  const auto& s = surface();
  auto engine = build_fuzzy_pid_engine(s.config().centroid_resolution);
  double worst = 0.0;
  for (std::size_t i = 0; i < s.n_e(); i += 5) {
    for (std::size_t j = 0; j < s.n_ec(); j += 3) {
      const double e = s.node_e(i), ec = s.node_ec(j);
      worst = std::max(worst, max_diff(s.evaluate(e, ec), evaluate_with_fuzzylite(*engine, e, ec)));
    }
  }
  std::printf("surface vs fuzzylite at grid nodes: max |error| = %.3g\n", worst);
  EXPECT_LT(worst, 1e-9);
}

// Between nodes the bilinear surface approximates fuzzylite's Mamdani/centroid output; stated
// tolerance 0.02 on outputs that span (−1, 1) (1 % of the range), over the whole universe.
TEST(FuzzySurface, MatchesFuzzyliteBetweenNodes) {
  const auto& s = surface();
  auto engine = build_fuzzy_pid_engine(s.config().centroid_resolution);
  std::mt19937 rng(20130913);
  std::uniform_real_distribution<double> ue(-41.0, 41.0), uec(-150.0, 150.0);
  std::uniform_real_distribution<double> ce(-12.0, 12.0), cec(-13.0, 13.0);  // the busy core
  double worst = 0.0, sum = 0.0;
  int n = 0;
  for (int k = 0; k < 4000; ++k) {
    const bool core = k % 4 != 0;
    const double e = core ? ce(rng) : ue(rng), ec = core ? cec(rng) : uec(rng);
    const double d = max_diff(s.evaluate(e, ec), evaluate_with_fuzzylite(*engine, e, ec));
    worst = std::max(worst, d);
    sum += d;
    ++n;
  }
  std::printf("surface vs fuzzylite at %d random points: max |error| = %.4f, mean %.5f\n", n, worst,
              sum / n);
  EXPECT_LT(worst, 0.02);
}

TEST(FuzzySurface, ZeroOutsideUniverses) {
  FuzzySurfaceConfig c;
  c.n_e = 21;
  c.n_ec = 23;
  const FuzzySurface s(c);
  const auto o = s.evaluate(-41.01, 0.0);
  EXPECT_EQ(o.dkc, 0.0);
  EXPECT_EQ(o.dti, 0.0);
  EXPECT_EQ(o.dtd, 0.0);
  EXPECT_EQ(s.evaluate(0.0, 150.5).dkc, 0.0);
  EXPECT_EQ(s.evaluate(std::nan(""), 0.0).dkc, 0.0);
  EXPECT_NE(s.evaluate(40.9, 0.0).dkc, 0.0);  // inside: PB plateau
}

TEST(FuzzySurface, RejectsBadGrid) {
  FuzzySurfaceConfig c;
  c.n_e = 1;
  EXPECT_THROW(FuzzySurface{c}, std::invalid_argument);
  c = {};
  c.e_lo = -5.0;  // cuts into the span where memberships change: clamping would be wrong
  EXPECT_THROW(FuzzySurface{c}, std::invalid_argument);
  c = {};
  c.ec_hi = 200.0;  // beyond the universe
  EXPECT_THROW(FuzzySurface{c}, std::invalid_argument);
}
