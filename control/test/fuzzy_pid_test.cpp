#include "spray/control/fuzzy_pid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>

using namespace spray::control;

namespace {
std::shared_ptr<const FuzzySurface> shared_surface() {
  // A coarse grid keeps the tests fast (each ctest case is its own process); the expectations
  // read the same surface, and its accuracy is fuzzy_surface_test's business.
  FuzzySurfaceConfig c;
  c.n_e = 21;
  c.n_ec = 23;
  c.centroid_resolution = 200;
  static const auto s = std::make_shared<const FuzzySurface>(c);
  return s;
}
FuzzyPidParams unscheduled() {  // the plain PID arithmetic: no fuzzy changes
  FuzzyPidParams p;
  p.g_kc = p.g_ti_s = p.g_td_s = 0.0;
  return p;
}
ControlInput input(double p_set, double p, double u_applied) {
  ControlInput in;
  in.dt_s = 1e-3;
  in.p_set_bar = p_set;
  in.p_bar = in.p_raw_bar = p;
  in.u_applied_prev = u_applied;
  return in;
}
}  // namespace

TEST(FuzzyPid, NameAndOutputKind) {
  auto p = FuzzyPidParams{};
  p.output_kind = OutputKind::AperturePercent;
  p.u_min = 0.0;
  p.u_max = 100.0;
  FuzzyPid pid(p, shared_surface());
  EXPECT_EQ(pid.name(), "fuzzy-pid");
  EXPECT_EQ(pid.output_kind(), OutputKind::AperturePercent);
}

TEST(FuzzyPid, PidArithmeticWithoutScheduling) {
  auto p = unscheduled();
  p.td0_s = 0.0;
  p.td_min_s = 0.0;
  FuzzyPid pid(p, shared_surface());
  pid.reset(0.0);
  double u = 0.0;
  for (int k = 1; k <= 100; ++k) {
    u = pid.step(input(3.1, 3.0, u)).u;
    const double expect = 24.0 * 0.1 + k * 24.0 * 1e-3 / (0.044 * 60.0) * 0.1;
    ASSERT_NEAR(u, expect, 1e-9) << "cycle " << k;
  }
  EXPECT_DOUBLE_EQ(pid.kc(), 24.0);
}

TEST(FuzzyPid, DerivativeActsOnMeasurementOnly) {
  FuzzyPid pid(unscheduled(), shared_surface());
  pid.reset(0.0);
  const double u0 = pid.step(input(3.0, 3.0, 0.0)).u;
  const double u1 = pid.step(input(3.2, 3.0, u0)).u;  // set-point step: no derivative kick
  EXPECT_NEAR(u1, 24.0 * 0.2 + 24.0 * 1e-3 / 2.64 * 0.2, 1e-9);
  const double u2 = pid.step(input(3.2, 3.01, u1)).u;  // measurement rises: derivative opposes
  EXPECT_LT(u2, 24.0 * 0.19);
}

TEST(FuzzyPid, TunerRunsAtItsPeriodAndAppliesStage3Gains) {
  FuzzyPid pid(FuzzyPidParams{}, shared_surface());
  pid.reset(0.0);
  double u = 0.0;
  u = pid.step(input(3.0, 3.0, u)).u;  // first cycle initialises e(kT − T)
  for (int k = 0; k < 49; ++k) u = pid.step(input(3.0, 3.0, u)).u;
  EXPECT_DOUBLE_EQ(pid.kc(), 24.0);  // 49 ms: not yet
  const auto out = pid.step(input(3.0, 3.0, u));
  const auto f = shared_surface()->evaluate(0.0, 0.0);  // E = EC = 0: rule (ZO, ZO), K_c PM
  EXPECT_NEAR(pid.kc(), 24.0 + 14.0 * f.dkc, 1e-12);
  EXPECT_GT(pid.kc(), 24.0 + 14.0 * 0.6);
  EXPECT_NEAR(pid.ti_s(), 2.64 + 2.1 * f.dti, 1e-12);
  EXPECT_NEAR(pid.td_s(), 0.402 + 0.48 * f.dtd, 1e-12);
  EXPECT_DOUBLE_EQ(out.diag.kp, pid.kc());
}

TEST(FuzzyPid, Stage4IgnoresChangesBelowThreshold) {
  FuzzyPid pid(FuzzyPidParams{}, shared_surface());
  pid.reset(0.0);
  double u = 0.0;
  for (int k = 0; k < 51; ++k) u = pid.step(input(3.0, 3.0, u)).u;
  const double kc_applied = pid.kc();
  // e = −0.002 bar → E = −0.02, EC = −0.4: the surface moves, but by less than k0 = 1.4.
  for (int k = 0; k < 50; ++k) u = pid.step(input(3.0, 3.002, u)).u;
  const auto f = shared_surface()->evaluate(-0.02, -0.4);
  const double proposed = 24.0 + 14.0 * f.dkc;
  EXPECT_NE(proposed, kc_applied);
  ASSERT_LT(std::fabs(proposed - kc_applied), 1.4);
  EXPECT_DOUBLE_EQ(pid.kc(), kc_applied);
}

TEST(FuzzyPid, IntegratorKeptAcrossGainUpdate) {
  FuzzyPidParams p;
  p.td0_s = 0.0;
  p.g_td_s = 0.0;
  FuzzyPid pid(p, shared_surface());
  pid.reset(2.0);
  double u = 0.0;
  for (int k = 0; k < 50; ++k) u = pid.step(input(3.0, 3.0, u)).u;  // e = 0: only the integrator
  EXPECT_DOUBLE_EQ(pid.kc(), 24.0);
  EXPECT_DOUBLE_EQ(u, 2.0);
  u = pid.step(input(3.0, 3.0, u)).u;  // tuner raises Kc (and Ti): with e = 0, u must not jump
  EXPECT_GT(pid.kc(), 30.0);
  EXPECT_DOUBLE_EQ(pid.integrator(), 2.0);
  EXPECT_DOUBLE_EQ(u, 2.0);
}

TEST(FuzzyPid, OutsideUniverseKeepsBaseline) {
  FuzzyPid pid(FuzzyPidParams{}, shared_surface());
  pid.reset(0.0);
  double u = 0.0;
  for (int k = 0; k < 200; ++k) u = pid.step(input(7.0, 2.0, u)).u;  // E = 50 > 41
  EXPECT_DOUBLE_EQ(pid.kc(), 24.0);
  EXPECT_DOUBLE_EQ(pid.ti_s(), 0.044 * 60.0);
}

TEST(FuzzyPid, ConditionalIntegrationAndLimits) {
  FuzzyPid pid(unscheduled(), shared_surface());
  pid.reset(0.0);
  double u = 0.0;
  for (int k = 0; k < 2000; ++k) u = pid.step(input(6.0, 2.0, u)).u;
  EXPECT_DOUBLE_EQ(u, 12.0);
  EXPECT_DOUBLE_EQ(pid.integrator(), 0.0);  // P alone saturates: never integrated
  // Error reverses: the output leaves saturation at once (no wound-up integrator).
  u = pid.step(input(2.0, 2.1, u)).u;
  EXPECT_LT(u, 0.0);
}

TEST(FuzzyPid, HoldsIntegratorWhileSupervisorStopsTheMotor) {
  FuzzyPid pid(unscheduled(), shared_surface());
  pid.reset(0.0);
  pid.step(input(3.1, 3.0, 0.0));
  const double i0 = pid.integrator();
  for (int k = 0; k < 100; ++k) pid.step(input(3.1, 3.0, 0.0));  // commanded 2.4 V, applied 0
  EXPECT_DOUBLE_EQ(pid.integrator(), i0);
}

TEST(FuzzyPid, ReverseActingAndOwnPidPeriod) {
  auto p = unscheduled();
  p.reverse_acting = true;
  p.output_kind = OutputKind::AperturePercent;
  p.u_min = 0.0;
  p.u_max = 100.0;
  p.pid_period_s = 0.01;
  p.td0_s = 0.0;
  FuzzyPid pid(p, shared_surface());
  pid.reset(50.0);
  double u = pid.step(input(10.0, 10.0, 50.0)).u;
  EXPECT_DOUBLE_EQ(u, 50.0);
  // Pressure above the set point: open the return valve (more aperture), but only every 10 ms.
  for (int k = 0; k < 9; ++k) EXPECT_DOUBLE_EQ(pid.step(input(10.0, 11.0, u)).u, 50.0);
  u = pid.step(input(10.0, 11.0, u)).u;
  EXPECT_NEAR(u, 50.0 + 24.0 * 1.0 + 24.0 * 0.01 / 2.64 * 1.0, 1e-9);
}

TEST(FuzzyPid, NonFiniteInputHoldsCommand) {
  FuzzyPid pid(unscheduled(), shared_surface());
  pid.reset(0.0);
  const double u = pid.step(input(3.1, 3.0, 0.0)).u;
  EXPECT_DOUBLE_EQ(pid.step(input(3.1, std::nan(""), u)).u, u);
  EXPECT_DOUBLE_EQ(pid.step(input(std::nan(""), 3.0, u)).u, u);
}

TEST(FuzzyPid, RejectsBadParameters) {
  auto p = FuzzyPidParams{};
  p.u_min = 5.0;
  p.u_max = 5.0;
  EXPECT_THROW(FuzzyPid(p, shared_surface()), std::invalid_argument);
  p = {};
  p.ti0_s = 0.0;
  EXPECT_THROW(FuzzyPid(p, shared_surface()), std::invalid_argument);
  p = {};
  p.tuner_period_s = 0.0;
  EXPECT_THROW(FuzzyPid(p, shared_surface()), std::invalid_argument);
  EXPECT_THROW(FuzzyPid(FuzzyPidParams{}, nullptr), std::invalid_argument);
}
