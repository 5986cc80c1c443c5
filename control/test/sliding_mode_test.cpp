#include "spray/control/sliding_mode.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>
#include <vector>

using namespace spray::control;

namespace {

// Minimal Rig A (rigs.md, 002 eq. 1–2): ẋ = K_m f_d(u); y = map(x(t−h)), h = 0.1 s while
// opening (x rising), 0.2 s while closing; check valve at 7 bar. Independent of DelayLine.
class MiniRigA {
 public:
  explicit MiniRigA(double p0_bar) : x_(map_.angle_deg(p0_bar)), hist_(400, x_) {}
  double pressure_bar() const {
    const double h = dir_ >= 0 ? 0.1 : 0.2;
    const auto k = static_cast<std::size_t>(h / kDt + 0.5);
    const double x_delayed = hist_[(head_ + hist_.size() - k) % hist_.size()];
    return std::min(map_.pressure_bar(x_delayed), 7.0);
  }
  void step(double u_v) {
    const double f = dead_zone_v(u_v, 2.72, 3.0);
    if (f > 0) dir_ = 1;
    if (f < 0) dir_ = -1;
    x_ = std::clamp(x_ + kDt * 1.71 * f, 0.0, 90.0);
    head_ = (head_ + 1) % hist_.size();
    hist_[head_] = x_;
  }
  static constexpr double kDt = 1e-3;

 private:
  ValveMap map_;
  double x_;
  std::vector<double> hist_;
  std::size_t head_ = 0;
  int dir_ = 1;
};

struct Trace {
  std::vector<double> p_bar;  // one per ms
  double max_abs_u_v = 0.0;
};

// Holds p_set0 for t_switch_s, then p_set1 until t_end_s.
Trace run(PressureController& law, double p_set0, double p_set1, double t_switch_s, double t_end_s) {
  MiniRigA rig(p_set0);
  Trace tr;
  law.reset(0.0);
  double u = 0.0;
  const auto n = static_cast<int>(t_end_s / MiniRigA::kDt);
  for (int k = 0; k < n; ++k) {
    const double t = k * MiniRigA::kDt;
    ControlInput in;
    in.dt_s = MiniRigA::kDt;
    in.p_set_bar = t < t_switch_s ? p_set0 : p_set1;
    in.p_bar = in.p_raw_bar = rig.pressure_bar();
    in.u_applied_prev = u;
    u = law.step(in).u;
    tr.max_abs_u_v = std::max(tr.max_abs_u_v, std::fabs(u));
    rig.step(u);
    tr.p_bar.push_back(in.p_bar);
  }
  return tr;
}

// Peak-to-peak pressure over [t0, t1).
double peak_to_peak(const Trace& tr, double t0, double t1) {
  const auto b = tr.p_bar.begin() + static_cast<long>(t0 / MiniRigA::kDt);
  const auto e = tr.p_bar.begin() + static_cast<long>(t1 / MiniRigA::kDt);
  const auto [lo, hi] = std::minmax_element(b, e);
  return *hi - *lo;
}
double mean(const Trace& tr, double t0, double t1) {
  double s = 0.0;
  const auto i0 = static_cast<std::size_t>(t0 / MiniRigA::kDt), i1 = static_cast<std::size_t>(t1 / MiniRigA::kDt);
  for (std::size_t i = i0; i < i1; ++i) s += tr.p_bar[i];
  return s / static_cast<double>(i1 - i0);
}
double max_after(const Trace& tr, double t0) {
  return *std::max_element(tr.p_bar.begin() + static_cast<long>(t0 / MiniRigA::kDt), tr.p_bar.end());
}

SlidingModeParams paper_params(double e_per_s, double h_hat_s) {
  SlidingModeParams p;  // defaults are 002 §6 / Table 1
  p.observer.e_per_s = e_per_s;
  p.observer.h_hat_s = h_hat_s;
  return p;
}

}  // namespace

TEST(SlidingModeLaw, NamesAndOutputKind) {
  SlidingModeLaw1 l1(paper_params(7, 0.15));
  SlidingModeLaw2 l2(paper_params(7, 0.0));
  EXPECT_EQ(l1.name(), "smc1");
  EXPECT_EQ(l2.name(), "smc2");
  EXPECT_EQ(l1.output_kind(), OutputKind::MotorVoltage);
}

TEST(SlidingModeLaw, Law1MatchesEq4OnFirstStep) {
  SlidingModeLaw1 law(paper_params(7, 0.15));
  ValveMap map;
  law.reset(0.0);
  ControlInput in;
  in.p_bar = in.p_raw_bar = 2.0;
  in.p_set_bar = 2.5;  // small enough not to saturate
  const ControlOutput out = law.step(in);
  const double s = map.angle_deg(2.0) - map.angle_deg(2.5);  // bumpless: x̂ = measured angle
  EXPECT_NEAR(out.diag.sliding_surface, s, 1e-9);
  EXPECT_NEAR(out.diag.observer_x_deg, map.angle_deg(2.0), 1e-9);
  EXPECT_NEAR(out.diag.observer_xd_deg, map.angle_deg(2.5), 1e-9);
  EXPECT_NEAR(out.u, -(4.0 * -1.0 + 5.85 * s) / 1.71, 1e-9);
  EXPECT_GT(out.u, 0.0);  // raise the pressure: drive x up
}

TEST(SlidingModeLaw, Law2AddsObserverCorrection) {
  SlidingModeLaw2 law(paper_params(7, 0.0));
  SlidingModeLaw1 law1(paper_params(7, 0.0));
  ControlInput in;
  in.p_bar = in.p_raw_bar = 3.0;
  in.p_set_bar = 3.0;
  law.reset(0.0);
  law1.reset(0.0);
  law.step(in);
  law1.step(in);
  in.p_bar = in.p_raw_bar = 3.5;  // measurement jumps: innovation > 0
  const auto o2 = law.step(in);
  const auto o1 = law1.step(in);
  const double corr = 7.0 * (o2.diag.measured_x_deg - law.observer().delayed_estimate_deg());
  EXPECT_GT(corr, 0.0);
  // Same surface, same observer: the laws differ by exactly −E(x(t−h) − x̂(t−ĥ))/K_m.
  EXPECT_NEAR(o2.diag.sliding_surface, o1.diag.sliding_surface, 1e-12);
  EXPECT_NEAR(o2.u - o1.u, -corr / 1.71, 1e-9);
}

TEST(SlidingModeLaw, SaturatesAndCompensatesDeadZone) {
  auto p = paper_params(7, 0.15);
  SlidingModeLaw1 law(p);
  ControlInput in;
  in.p_bar = in.p_raw_bar = 0.5;
  in.p_set_bar = 6.5;
  law.reset(0.0);
  EXPECT_DOUBLE_EQ(law.step(in).u, 12.0);
  p.dead_zone_compensation = true;
  SlidingModeLaw1 comp(p);
  SlidingModeLaw1 plain(paper_params(7, 0.15));
  in.p_bar = in.p_raw_bar = 3.0;
  in.p_set_bar = 3.05;
  comp.reset(0.0);
  plain.reset(0.0);
  const double u_plain = plain.step(in).u;
  const double u_comp = comp.step(in).u;
  EXPECT_NEAR(u_comp - u_plain, 2.72, 1e-9);
  EXPECT_NEAR(dead_zone_v(u_comp, 2.72, 3.0), u_plain, 1e-9);  // f_d(u') = u
}

TEST(SlidingModeLaw, BoundaryLayerMakesSwitchingContinuous) {
  auto p = paper_params(7, 0.15);
  p.boundary_layer_deg = 0.5;
  SlidingModeLaw1 law(p);
  ValveMap map;
  ControlInput in;
  in.p_bar = in.p_raw_bar = 3.0;
  in.p_set_bar = map.pressure_bar(map.angle_deg(3.0) + 0.1);  // s = −0.1°, inside the layer
  law.reset(0.0);
  const auto out = law.step(in);
  EXPECT_NEAR(out.diag.sliding_surface, -0.1, 1e-9);
  EXPECT_NEAR(out.u, -(4.0 * (-0.1 / 0.5) + 5.85 * -0.1) / 1.71, 1e-9);
}

TEST(SlidingModeLaw, NonFiniteInputGivesMotorStop) {
  SlidingModeLaw2 law(paper_params(7, 0.0));
  ControlInput in;
  in.p_bar = in.p_raw_bar = 3.0;
  in.p_set_bar = 3.0;
  law.reset(0.0);
  law.step(in);
  in.p_set_bar = std::nan("");
  EXPECT_DOUBLE_EQ(law.step(in).u, 0.0);
  in.p_set_bar = 3.0;
  in.p_bar = std::nan("");
  EXPECT_TRUE(std::isfinite(law.step(in).u));
}

TEST(SlidingModeLaw, ObserverFollowsAppliedCommandNotOwnOutput) {
  SlidingModeLaw1 law(paper_params(7, 0.15));
  ControlInput in;
  in.p_bar = in.p_raw_bar = 2.0;
  in.p_set_bar = 5.0;
  law.reset(0.0);
  const double x0 = law.step(in).diag.observer_x_deg;
  for (int k = 0; k < 100; ++k) {
    in.u_applied_prev = 0.0;  // a supervisor holds the motor stopped
    EXPECT_GT(law.step(in).u, 3.0);
  }
  // No motion applied and none measured: the estimate must not have moved.
  EXPECT_NEAR(law.observer().x_hat_deg(), x0, 1e-9);
}

TEST(SlidingModeLaw, RejectsBadParameters) {
  auto p = paper_params(7, 0.15);
  p.u_max_v = 0.0;
  EXPECT_THROW(SlidingModeLaw1{p}, std::invalid_argument);
  p = paper_params(7, 0.15);
  p.boundary_layer_deg = -1.0;
  EXPECT_THROW(SlidingModeLaw2{p}, std::invalid_argument);
  p = paper_params(7, 0.3);  // ĥ beyond h_max
  EXPECT_THROW(SlidingModeLaw2{p}, std::invalid_argument);
}

TEST(SlidingModeDesign, PaperNumbersViolateTheirOwnConditions) {
  const auto c = check_sliding_mode_design(paper_params(7, 0.15));
  EXPECT_NEAR(c.switching_amplitude_v, 4.0 / 1.71, 1e-12);
  EXPECT_FALSE(c.overcomes_dead_zone);  // 2.34 < c1 = 3 (rigs.md)
  EXPECT_FALSE(c.theorem2_gain);        // 4 < 1.71·2.72 = 4.65
  EXPECT_NEAR(c.m1, 4.0 - 1.71 * 3.0, 1e-12);
  EXPECT_FALSE(c.m1_positive);
  EXPECT_FALSE(c.theorem1.has_value());  // E = 7 < 7.85
  EXPECT_EQ(c.warnings().size(), 3u);

  auto p = paper_params(12, 0.15);
  p.u_d_v = 6.0;
  const auto ok = check_sliding_mode_design(p);
  EXPECT_TRUE(ok.overcomes_dead_zone && ok.theorem2_gain && ok.m1_positive);
  ASSERT_TRUE(ok.theorem1.has_value());
  EXPECT_EQ(ok.warnings().size(), 1u);
}

// --- closed loop on the minimal Rig A -------------------------------------------------------

TEST(SlidingModeClosedLoop, Law2PaperParamsReachesStep2To4Bar) {
  SlidingModeLaw2 law(paper_params(7, 0.0));
  const Trace tr = run(law, 2.0, 4.0, 2.0, 7.0);
  const double p_end = mean(tr, 6.0, 7.0);
  std::printf("smc2 E=7 h^=0: 2->4 bar, mean last 1 s %.3f bar, max %.3f, ripple %.3f\n", p_end,
              max_after(tr, 2.0), peak_to_peak(tr, 6.0, 7.0));
  EXPECT_NEAR(p_end, 4.0, 0.2);  // within 5 %: the paper's u_d leaves an offset band (rigs.md)
  EXPECT_LT(max_after(tr, 2.0), 5.0);
}

TEST(SlidingModeClosedLoop, Law1PaperParamsIsBounded) {
  SlidingModeLaw1 law(paper_params(7, 0.15));
  const Trace tr = run(law, 2.0, 4.0, 2.0, 12.0);
  std::printf("smc1 E=7 h^=0.15: mean last 2 s %.3f bar, max %.3f, ripple %.3f\n", mean(tr, 10.0, 12.0),
              max_after(tr, 2.0), peak_to_peak(tr, 10.0, 12.0));
  EXPECT_NEAR(mean(tr, 10.0, 12.0), 4.0, 0.3);
  EXPECT_LT(peak_to_peak(tr, 10.0, 12.0), 0.3);
  EXPECT_LT(max_after(tr, 2.0), 6.0);
}

TEST(SlidingModeClosedLoop, Law1HighObserverGainMisbehaves) {
  SlidingModeLaw1 law(paper_params(12, 0.15));
  const Trace tr = run(law, 2.0, 4.0, 2.0, 12.0);
  const double ripple = peak_to_peak(tr, 8.0, 12.0);
  const double p_end = mean(tr, 10.0, 12.0);
  std::printf("smc1 E=12 h^=0.15: mean last 2 s %.3f bar, ripple %.3f\n", p_end, ripple);
  EXPECT_TRUE(ripple > 1.0 || std::fabs(p_end - 4.0) > 1.0);  // oscillates or runs away
}

TEST(SlidingModeClosedLoop, Law2HighObserverGainStaysBounded) {
  SlidingModeLaw2 law(paper_params(30, 0.0));
  const Trace tr = run(law, 2.0, 4.0, 2.0, 12.0);
  std::printf("smc2 E=30 h^=0: mean last 2 s %.3f bar, max %.3f, ripple %.3f\n", mean(tr, 10.0, 12.0),
              max_after(tr, 2.0), peak_to_peak(tr, 10.0, 12.0));
  EXPECT_NEAR(mean(tr, 10.0, 12.0), 4.0, 0.3);
  EXPECT_LT(peak_to_peak(tr, 10.0, 12.0), 0.5);
}

// rigs.md: with a fixed ĥ, steps in the slow (0.2 s, closing) direction overshoot; an ĥ that
// follows the motor direction removes most of it.
TEST(SlidingModeClosedLoop, DirectionFollowingDelayEstimateLimitsOvershoot) {
  const auto overshoot_pct = [](bool follow, double p0, double p1) {
    auto p = paper_params(7, 0.15);
    p.observer.follow_direction = follow;
    SlidingModeLaw1 law(p);
    const Trace tr = run(law, p0, p1, 2.0, 7.0);
    const auto b = tr.p_bar.begin() + 2000;
    const double past = p1 > p0 ? *std::max_element(b, tr.p_bar.end()) - p1
                                : p1 - *std::min_element(b, tr.p_bar.end());
    return 100.0 * std::max(past, 0.0) / std::fabs(p1 - p0);
  };
  for (const auto& [p0, p1] : {std::pair{5.0, 2.0}, std::pair{2.0, 5.0}, std::pair{4.0, 3.0}}) {
    const double fixed = overshoot_pct(false, p0, p1);
    const double follow = overshoot_pct(true, p0, p1);
    std::printf("smc1 E=7 %.0f->%.0f bar overshoot: fixed h^=0.15 %.1f %%, direction-following %.1f %%\n",
                p0, p1, fixed, follow);
    EXPECT_LT(follow, 5.0);
    EXPECT_LE(follow, fixed + 1e-9);
  }
}

// Section-aware map: with half the nozzles closed, x̂_d is the angle at which the balance gives
// the set point with 6 nozzles, and x(t−h) is recovered through the same relation; unknown
// nozzle count (< 0) keeps the paper's map.
TEST(SlidingModeSections, DesiredAndMeasuredAnglesUseTheOpenNozzleCount) {
  SlidingModeParams p;
  p.sections = {.pump_flow_lpm = 40.0, .nominal_nozzles = 12, .k_n_lpm_per_sqrtpa = 1.2 / std::sqrt(3e5)};
  SlidingModeLaw2 law(p);
  const ValveMap& map = law.map();
  const SectionBalance& b = law.balance();
  const double x_true = 70.0;  // the valve's angle; with 6 nozzles it gives more than map(x)
  const double p_meas = b.pressure_bar(map.pressure_bar(x_true), 6);
  EXPECT_GT(p_meas, map.pressure_bar(x_true));
  law.reset(0.0);
  ControlInput in;
  in.p_set_bar = 3.0;
  in.p_bar = in.p_raw_bar = p_meas;
  in.open_nozzles = 6;
  const ControlOutput out = law.step(in);
  EXPECT_NEAR(out.diag.measured_x_deg, x_true, 1e-9);
  EXPECT_NEAR(out.diag.observer_xd_deg, map.angle_deg(b.nominal_pressure_bar(3.0, 6)), 1e-12);
  EXPECT_LT(out.diag.observer_xd_deg, map.angle_deg(3.0));  // fewer nozzles: less closing needed
  SlidingModeLaw2 nominal(p);
  nominal.reset(0.0);
  in.open_nozzles = -1;
  EXPECT_NEAR(nominal.step(in).diag.observer_xd_deg, map.angle_deg(3.0), 1e-12);
}
