#include "spray/control/split_pi.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace spray::control;

namespace {
constexpr double kDt = 0.01;

// Rig B-like: opening lowers the pressure; p_static = 15.5 − 0.1·aperture, first order 1.1 s.
struct ReversePlant {
  double p = 15.5 - 0.1 * 40.0;
  double step(double aperture, double dt) {
    p += (1.0 - std::exp(-dt / 1.1)) * ((15.5 - 0.1 * aperture) - p);
    return p;
  }
};

SplitPiParams very_different_gains() {
  SplitPiParams p;
  p.opening = {.kp = -1.0, .ti_s = 2.0, .u_min = 0.0, .u_max = 100.0};
  p.closing = {.kp = -8.0, .ti_s = 0.5, .u_min = 0.0, .u_max = 100.0};
  return p;
}
}  // namespace

TEST(SplitPi, DirectionFollowsTheSignOfTheRequiredCorrection) {
  SplitPi pi(SplitPiParams{});  // negative gains: Rig B
  pi.reset(40.0, kOpening);
  pi.step(10.0, 9.0, kDt);  // pressure too low → close the valve
  EXPECT_EQ(pi.direction(), kClosing);
  for (int k = 0; k < 100; ++k) pi.step(10.0, 11.0, kDt);  // too high → open
  EXPECT_EQ(pi.direction(), kOpening);
  pi.step(10.0, 10.03, kDt);  // inside the dead band: keep
  pi.step(10.0, 9.98, kDt);
  EXPECT_EQ(pi.direction(), kOpening);
}

TEST(SplitPi, SwitchIsBumplessWhereANaiveSwitchJumps) {
  SplitPi pi(very_different_gains());
  Pid naive_open(very_different_gains().opening), naive_close(very_different_gains().closing);
  pi.reset(50.0, kClosing);
  naive_open.reset(50.0);
  naive_close.reset(50.0);
  // Measurement ramps slowly through the set point: the correction changes sign.
  double max_jump = 0.0, naive_max_jump = 0.0, prev = 50.0, naive_prev = 50.0;
  for (int k = 0; k < 400; ++k) {
    const double y = 9.0 + 0.005 * k;  // 9 → 11 bar, r = 10
    const double u = pi.step(10.0, y, kDt);
    const double uo = naive_open.step(10.0, y, kDt), uc = naive_close.step(10.0, y, kDt);
    const double naive = (10.0 - y) < -0.05 ? uo : (10.0 - y) > 0.05 ? uc : naive_prev;
    if (k > 0) {
      max_jump = std::fmax(max_jump, std::fabs(u - prev));
      naive_max_jump = std::fmax(naive_max_jump, std::fabs(naive - naive_prev));
    }
    prev = u;
    naive_prev = naive;
  }
  EXPECT_EQ(pi.direction(), kOpening);
  EXPECT_GT(naive_max_jump, 1.0);  // the disturbance 000 warns about
  EXPECT_LT(max_jump, 0.25);       // per 10 ms step: the gains' own action (≈0.2), no bump
}

TEST(SplitPi, AuthorityPassesAlongTheRamp) {
  SplitPiParams p = very_different_gains();
  p.ramp_time_s = 1.0;
  SplitPi pi(p);
  pi.reset(50.0, kClosing);
  pi.step(10.0, 11.0, kDt);  // switch to opening
  EXPECT_EQ(pi.direction(), kOpening);
  EXPECT_TRUE(pi.ramping());
  for (int k = 1; k < 50; ++k) pi.step(10.0, 11.0, kDt);
  EXPECT_NEAR(pi.ramp_fraction(), 0.5, 0.011);
  for (int k = 0; k < 51; ++k) pi.step(10.0, 11.0, kDt);
  EXPECT_FALSE(pi.ramping());
  EXPECT_DOUBLE_EQ(pi.ramp_fraction(), 1.0);
}

TEST(SplitPi, ReversalMidRampStaysContinuous) {
  SplitPiParams p = very_different_gains();
  p.ramp_time_s = 1.0;
  SplitPi pi(p);
  pi.reset(50.0, kClosing);
  double prev = 50.0, max_jump = 0.0, fraction_at_reversal = -1.0;
  for (int k = 0; k < 120; ++k) {
    const double y = 10.5 - 0.01 * k;  // opening wanted first, closing after ≈55 steps
    const int dir_before = pi.direction();
    const bool was_ramping = pi.ramping();
    const double u = pi.step(10.0, y, kDt);
    if (dir_before == kOpening && pi.direction() == kClosing && was_ramping) fraction_at_reversal = pi.ramp_fraction();
    if (k > 0) max_jump = std::fmax(max_jump, std::fabs(u - prev));
    prev = u;
  }
  EXPECT_GT(fraction_at_reversal, 0.3);  // reversed while the first ramp was under way
  EXPECT_LT(fraction_at_reversal, 0.7);
  EXPECT_LT(max_jump, 0.25);
}

TEST(SplitPi, ClosedLoopTracksStepsBothWays) {
  SplitPi pi(SplitPiParams{});
  ReversePlant plant;
  pi.reset(40.0, kOpening);
  for (double r : {12.0, 8.0, 10.0}) {
    for (int k = 0; k < 2000; ++k) plant.step(pi.step(r, plant.p, kDt), kDt);
    EXPECT_NEAR(plant.p, r, 0.02) << r;
  }
}

TEST(SplitPi, InvalidParamsThrow) {
  SplitPiParams p;
  p.closing.kp = +3.3;  // opposite sign to opening
  EXPECT_THROW(SplitPi{p}, std::invalid_argument);
  p = SplitPiParams{};
  p.ramp_time_s = -1.0;
  EXPECT_THROW(SplitPi{p}, std::invalid_argument);
}
