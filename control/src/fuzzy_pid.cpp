#include "spray/control/fuzzy_pid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {

const FuzzyPidParams& validated(const FuzzyPidParams& p) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("fuzzy_pid.") + what);
  };
  const auto fin = [](double v) { return std::isfinite(v); };
  require(fin(p.u_min) && fin(p.u_max) && p.u_min < p.u_max, "u_min must be < u_max (both finite)");
  require(fin(p.kc0), "kc0 must be finite");
  require(fin(p.ti_min_s) && p.ti_min_s > 0.0, "ti_min_s must be > 0");
  require(fin(p.ti0_s) && p.ti0_s >= p.ti_min_s, "ti0_s must be >= ti_min_s");
  require(fin(p.td_min_s) && p.td_min_s >= 0.0, "td_min_s must be >= 0");
  require(fin(p.td0_s) && p.td0_s >= p.td_min_s, "td0_s must be >= td_min_s");
  require(fin(p.derivative_filter_n) && p.derivative_filter_n > 0.0, "derivative_filter_n must be > 0");
  require(fin(p.applied_mismatch_tolerance) && p.applied_mismatch_tolerance >= 0.0,
          "applied_mismatch_tolerance must be >= 0");
  require(fin(p.g_e_per_bar) && p.g_e_per_bar > 0.0, "g_e_per_bar must be > 0");
  require(fin(p.g_ec_s_per_bar) && p.g_ec_s_per_bar >= 0.0, "g_ec_s_per_bar must be >= 0");
  require(fin(p.g_kc) && p.g_kc >= 0.0, "g_kc must be >= 0");
  require(fin(p.g_ti_s) && p.g_ti_s >= 0.0, "g_ti_s must be >= 0");
  require(fin(p.g_td_s) && p.g_td_s >= 0.0, "g_td_s must be >= 0");
  require(fin(p.update_threshold_fraction) && p.update_threshold_fraction >= 0.0,
          "update_threshold_fraction must be >= 0");
  require(fin(p.tuner_period_s) && p.tuner_period_s > 0.0, "tuner_period_s must be > 0");
  require(fin(p.pid_period_s) && p.pid_period_s >= 0.0, "pid_period_s must be >= 0");
  return p;
}

// Stage 4: adopt the new Δ only when it moved by more than the threshold.
void stage4(double proposed, double threshold, double& applied) noexcept {
  if (std::fabs(proposed - applied) > threshold) applied = proposed;
}

constexpr double kPeriodSlack = 1e-9;  // accumulated dt may fall short of the period by rounding

}  // namespace

FuzzyPid::FuzzyPid(const FuzzyPidParams& p)
    : FuzzyPid(p, std::make_shared<const FuzzySurface>(validated(p).surface)) {}

FuzzyPid::FuzzyPid(const FuzzyPidParams& p, std::shared_ptr<const FuzzySurface> surface)
    : p_(validated(p)), surface_(std::move(surface)) {
  if (!surface_) throw std::invalid_argument("fuzzy_pid: surface must not be null");
  reset(0.0);
}

double FuzzyPid::ti_s() const noexcept { return std::max(p_.ti0_s + d_ti_applied_, p_.ti_min_s); }
double FuzzyPid::td_s() const noexcept { return std::max(p_.td0_s + d_td_applied_, p_.td_min_s); }

void FuzzyPid::reset(double u0) {
  integ_ = std::isfinite(u0) ? std::clamp(u0, p_.u_min, p_.u_max) : 0.0;
  u_ = integ_;
  d_kc_applied_ = d_ti_applied_ = d_td_applied_ = 0.0;
  tuner_elapsed_s_ = 0.0;
  pid_elapsed_s_ = 0.0;
  d_term_ = 0.0;
  first_ = true;
}

void FuzzyPid::run_tuner(double e, double dt_s) noexcept {
  const double big_e = p_.g_e_per_bar * e;                           // 001 eq. 2
  const double big_ec = p_.g_ec_s_per_bar * (e - e_prev_tuner_) / dt_s;  // 001 eq. 3
  e_prev_tuner_ = e;
  const FuzzyTuningOutputs f = surface_->evaluate(big_e, big_ec);    // stage 2
  const double f4 = p_.update_threshold_fraction;
  stage4(p_.g_kc * f.dkc, f4 * p_.g_kc, d_kc_applied_);              // 001 eqs. 10 + stage 4
  stage4(p_.g_ti_s * f.dti, f4 * p_.g_ti_s, d_ti_applied_);          // 001 eq. 11
  stage4(p_.g_td_s * f.dtd, f4 * p_.g_td_s, d_td_applied_);          // 001 eq. 12
}

double FuzzyPid::run_pid(double e, double pv, double dt_s, double u_applied_prev) noexcept {
  const double kc = kc0_plus(d_kc_applied_), ti = ti_s(), td = td_s();
  // Derivative on the measurement, first-order filtered (backward Euler).
  const double tf = td / p_.derivative_filter_n;
  d_term_ = (tf * d_term_ - kc * td * (pv - pv_prev_)) / (tf + dt_s);
  pv_prev_ = pv;
  const double prop = kc * e;
  // Conditional integration: not while the output, or what the actuator actually took last
  // cycle, is limited in the direction the error pushes.
  const double step_i = kc * dt_s / ti * e;
  const double u_try = prop + integ_ + step_i + d_term_;
  const bool pushes_up = step_i > 0.0, pushes_down = step_i < 0.0;
  bool hold = (u_try > p_.u_max && pushes_up) || (u_try < p_.u_min && pushes_down);
  if (std::isfinite(u_applied_prev)) {
    const double clipped = u_ - u_applied_prev;  // > 0: downstream took less than commanded
    const double tol = p_.applied_mismatch_tolerance;
    hold = hold || (clipped > tol && pushes_up) || (clipped < -tol && pushes_down);
  }
  if (!hold) integ_ = std::clamp(integ_ + step_i, p_.u_min, p_.u_max);
  return std::clamp(prop + integ_ + d_term_, p_.u_min, p_.u_max);
}

ControlOutput FuzzyPid::step(const ControlInput& in) {
  ControlOutput out;
  const double sigma = p_.reverse_acting ? -1.0 : 1.0;
  const double e = sigma * (in.p_set_bar - in.p_bar);
  const double pv = sigma * in.p_bar;
  const double dt = in.dt_s;
  if (!std::isfinite(e) || !(dt > 0.0) || !std::isfinite(dt)) {
    // Safe result: hold the last command (a held aperture, or the last voltage, which the
    // supervisor's command timeout covers) without touching the state.
    out.u = u_;
  } else if (first_) {
    e_prev_tuner_ = e;
    pv_prev_ = pv;
    first_ = false;
    u_ = run_pid(e, pv, dt, kNaN);
    pid_elapsed_s_ = 0.0;
    out.u = u_;
  } else {
    tuner_elapsed_s_ += dt;
    if (tuner_elapsed_s_ + kPeriodSlack >= p_.tuner_period_s) {
      run_tuner(e, tuner_elapsed_s_);
      tuner_elapsed_s_ = 0.0;
    }
    pid_elapsed_s_ += dt;
    if (pid_elapsed_s_ + kPeriodSlack >= p_.pid_period_s) {
      u_ = run_pid(e, pv, pid_elapsed_s_, in.u_applied_prev);
      pid_elapsed_s_ = 0.0;
    }
    out.u = u_;
  }
  out.diag.kp = kc();
  out.diag.ti_s = ti_s();
  out.diag.td_s = td_s();
  return out;
}

}  // namespace spray::control
