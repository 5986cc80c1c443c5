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
  explicit MiniRigA(double p0_bar, double k_m = 1.71, double c0 = 2.72, double c1 = 3.0)
      : k_m_(k_m), c0_(c0), c1_(c1), x_(map_.angle_deg(p0_bar)), hist_(400, x_) {}
  double pressure_bar() const {
    const double h = dir_ >= 0 ? 0.1 : 0.2;
    const auto k = static_cast<std::size_t>(h / kDt + 0.5);
    const double x_delayed = hist_[(head_ + hist_.size() - k) % hist_.size()];
    return std::min(map_.pressure_bar(x_delayed), 7.0);
  }
  void step(double u_v) {
    const double f = dead_zone_v(u_v, c0_, c1_);
    if (f > 0) dir_ = 1;
    if (f < 0) dir_ = -1;
    x_ = std::clamp(x_ + kDt * k_m_ * f, 0.0, 90.0);
    head_ = (head_ + 1) % hist_.size();
    hist_[head_] = x_;
  }
  static constexpr double kDt = 1e-3;

 private:
  ValveMap map_;
  double k_m_, c0_, c1_;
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

namespace {

// The shipped smc2 of config/rig-a.toml, less the section map.
SlidingModeParams shipped_smc2() {
  SlidingModeParams p;
  p.observer.e_per_s = 3.0;
  p.observer.follow_direction = true;
  p.observer.h_hat_open_s = 0.1;
  p.observer.h_hat_close_s = 0.2;
  p.observer.delay_uncertainty_frac = 0.25;
  p.observer.ripple_margin_deg = 1.0;
  p.a_per_s = 30.0;
  p.u_d_v = 7.0;
  p.boundary_layer_deg = 0.02;
  p.rest_enter_pct = 0.1;
  p.rest_release_pct = 0.6;
  p.rest_release_min_bar = 0.02;
  p.rest_min_rate_deg_s = 1.0;
  p.setpoint_rate_lowpass_hz = 3.0;
  p.correction_lowpass_hz = 3.0;
  p.zero_inside_dead_zone = true;
  p.ramp_dead_zone_feedforward = true;
  p.ramp_boundary_layer_deg = 0.2;
  p.gain.enabled = true;
  return p;
}

// Set points (t_s, bar) held until the next; returns the pressure every ms.
std::vector<double> run_steps(PressureController& law, MiniRigA& rig,
                              const std::vector<std::pair<double, double>>& steps, double t_end_s) {
  std::vector<double> p;
  law.reset(0.0);
  double u = 0.0;
  for (int k = 0; k < static_cast<int>(t_end_s / MiniRigA::kDt); ++k) {
    const double t = k * MiniRigA::kDt;
    ControlInput in;
    in.dt_s = MiniRigA::kDt;
    for (const auto& [ts, bar] : steps)
      if (t >= ts) in.p_set_bar = bar;
    in.p_bar = in.p_raw_bar = rig.pressure_bar();
    in.u_applied_prev = u;
    u = law.step(in).u;
    rig.step(u);
    p.push_back(in.p_bar);
  }
  return p;
}

double overshoot_pct(const std::vector<double>& p, double t0, double t1, double from, double to) {
  const auto b = p.begin() + static_cast<long>(t0 / MiniRigA::kDt);
  const auto e = p.begin() + static_cast<long>(t1 / MiniRigA::kDt);
  const double past = to > from ? *std::max_element(b, e) - to : to - *std::min_element(b, e);
  return 100.0 * std::max(past, 0.0) / std::fabs(to - from);
}

}  // namespace

// Robustness (issue 8): a valve 15 % faster than its model. With the gain measured online the
// first step stops short (caution) and the later ones land; with 002's fixed K_m each overshoots
// by about the gain error.
TEST(SlidingModeGainAdaptation, AFasterRigDoesNotOvershoot) {
  const std::vector<std::pair<double, double>> steps{{0.0, 2.0}, {1.0, 4.0}, {4.0, 3.0}, {7.0, 5.0}};
  const auto worst = [&](bool adapt) {
    auto p = shipped_smc2();
    p.gain.enabled = adapt;
    SlidingModeLaw2 law(p);
    MiniRigA rig(2.0, 1.15 * 1.71);
    const auto tr = run_steps(law, rig, steps, 10.0);
    double w = 0.0;
    for (std::size_t i = 1; i < steps.size(); ++i)
      w = std::max(w, overshoot_pct(tr, steps[i].first, i + 1 < steps.size() ? steps[i + 1].first : 10.0,
                                    steps[i - 1].second, steps[i].second));
    if (adapt) {
      EXPECT_NEAR(law.gain_estimator().gain_scale(), 1.15, 0.03);
    }
    return w;
  };
  const double fixed = worst(false), adapted = worst(true);
  std::printf("K_m +15 %%: worst overshoot %.1f %% with 002's K_m, %.1f %% measured online\n", fixed, adapted);
  EXPECT_GT(fixed, 8.0);
  EXPECT_LT(adapted, 5.0);
}

// A command inside the model's dead zone is 0 V: on a rig whose dead zone is narrower it would
// turn the motor while x̂ stands still.
TEST(SlidingModeLaw, NoCommandInsideTheModelsDeadZone) {
  auto p = shipped_smc2();
  p.rest_release_pct = p.rest_enter_pct = 0.0;  // no rest band: the law drives on any s
  p.rest_release_min_bar = 0.0;
  p.boundary_layer_deg = 1.0;  // a small s gives a small command
  for (bool zero : {false, true}) {
    p.zero_inside_dead_zone = zero;
    SlidingModeLaw2 law(p);
    law.reset(0.0);
    ControlInput in;
    in.dt_s = 1e-3;
    in.p_bar = in.p_raw_bar = 3.0;
    in.p_set_bar = 3.0;
    law.step(in);         // x̂ starts at the measurement
    in.p_set_bar = 3.01;  // s ≈ −0.016°: u_d·s/φ/K_m ≈ 0.07 V
    const double u = law.step(in).u;
    if (zero) {
      EXPECT_EQ(u, 0.0);
    } else {
      EXPECT_GT(u, 0.0);
      EXPECT_LT(u, 3.0);
    }
  }
}

// On a speed ramp the tracking term goes through the dead zone's inverse: with the same inputs,
// the command differs by exactly c0·sign(ẋ̂_d) while the set point moves, and not at all on a
// steady set point.
TEST(SlidingModeLaw, RampFeedForwardInvertsTheDeadZone) {
  auto p = shipped_smc2();
  p.gain.enabled = false;
  p.zero_inside_dead_zone = false;
  p.u_max_v = 100.0;  // no saturation: the difference is the term itself
  auto with = p, without = p;
  with.ramp_dead_zone_feedforward = true;
  without.ramp_dead_zone_feedforward = false;
  SlidingModeLaw2 a(with), b(without);
  a.reset(0.0);
  b.reset(0.0);
  for (int k = 0; k < 1500; ++k) {
    const double t = k * 1e-3;
    ControlInput in;
    in.dt_s = 1e-3;
    in.p_set_bar = t < 0.5 ? 3.0 : 3.0 - 1.0 * (t - 0.5);  // −1 bar/s from 0.5 s
    in.p_bar = in.p_raw_bar = 3.0;  // the same measurement for both, motor reported stopped
    const double ua = a.step(in).u, ub = b.step(in).u;
    if (t < 0.5) {
      EXPECT_DOUBLE_EQ(ua, ub) << "t=" << t;
    } else if (t > 1.0) {
      EXPECT_NEAR(ua - ub, -p.observer.c0_v, 1e-9) << "t=" << t;
    }
  }
}
