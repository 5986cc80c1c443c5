#include "spray/control/speed_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace spray::control {

const char* to_string(GroundSpeedSourceKind k) noexcept {
  switch (k) {
    case GroundSpeedSourceKind::None: return "none";
    case GroundSpeedSourceKind::Radar: return "radar";
    case GroundSpeedSourceKind::Gnss: return "gnss";
    case GroundSpeedSourceKind::MachineSelected: return "machine-selected";
  }
  return "?";
}

namespace {

void check(double v, const char* name, bool positive) {
  if (!std::isfinite(v) || v < 0.0 || (positive && v == 0.0)) {
    throw std::invalid_argument(std::string("SpeedFusionParams.") + name + " must be finite and " +
                                (positive ? "> 0" : ">= 0"));
  }
}

}  // namespace

SpeedFusion::SpeedFusion(const SpeedFusionParams& params) : p_(params) {
  check(p_.wheel_calibration, "wheel_calibration", true);
  if (p_.wheel_calibration < 0.5 || p_.wheel_calibration > 2.0) {
    throw std::invalid_argument("SpeedFusionParams.wheel_calibration must lie within [0.5, 2]");
  }
  check(p_.wheel_sigma_mps, "wheel_sigma_mps", true);
  check(p_.ground_sigma_frac, "ground_sigma_frac", false);
  check(p_.ground_sigma_floor_mps, "ground_sigma_floor_mps", true);
  check(p_.jerk_psd, "jerk_psd", true);
  check(p_.slip_q_per_m, "slip_q_per_m", false);
  check(p_.initial_slip_sigma, "initial_slip_sigma", true);
  check(p_.min_speed_mps, "min_speed_mps", false);
  check(p_.dropout_warn_s, "dropout_warn_s", true);
  check(p_.disagreement_bound, "disagreement_bound", true);
  check(p_.disagreement_confirm_s, "disagreement_confirm_s", false);
  check(p_.disagreement_clear_s, "disagreement_clear_s", false);
  f_ = p_.wheel_calibration;
  pf_ = p_.initial_slip_sigma * p_.initial_slip_sigma;
  st_.wheel_factor = f_;
  st_.wheel_factor_sigma = p_.initial_slip_sigma;
}

bool SpeedFusion::wheel_at(int64_t t_ns, double& v) const noexcept {
  // Newest first; linear between the two frames around t_ns.
  const WheelPoint* newer = nullptr;
  for (std::size_t i = 0; i < hist_n_; ++i) {
    const WheelPoint& w = hist_[(hist_head_ + kHistory - 1 - i) % kHistory];
    if (w.t_ns <= t_ns) {
      if (newer == nullptr) {
        v = w.v;  // t_ns is after the newest frame: the frame in force
        return true;
      }
      const double span = static_cast<double>(newer->t_ns - w.t_ns);
      const double x = span > 0.0 ? static_cast<double>(t_ns - w.t_ns) / span : 1.0;
      v = w.v + x * (newer->v - w.v);
      return true;
    }
    newer = &w;
  }
  return false;  // older than the history
}

void SpeedFusion::predict(double dt) noexcept {
  const double q = p_.jerk_psd;
  v_ += a_ * dt;
  p00_ += 2.0 * dt * p01_ + dt * dt * p11_ + q * dt * dt * dt / 3.0;
  p01_ += dt * p11_ + q * dt * dt / 2.0;
  p11_ += q * dt;
}

void SpeedFusion::correct(double y, double h1, double r) noexcept {
  // H = [1, h1]
  const double ph0 = p00_ + h1 * p01_, ph1 = p01_ + h1 * p11_;
  const double s = ph0 + h1 * ph1 + r;
  if (!(s > 0.0)) return;
  const double k0 = ph0 / s, k1 = ph1 / s;
  const double innov = y - (v_ + h1 * a_);
  v_ += k0 * innov;
  a_ += k1 * innov;
  p00_ -= k0 * ph0;
  p01_ -= k0 * ph1;
  p11_ -= k1 * ph1;
}

double SpeedFusion::ground_sigma(const GroundSpeedMeasurement& g) const noexcept {
  if (g.sigma_mps > 0.0 && std::isfinite(g.sigma_mps)) return g.sigma_mps;
  return std::max(p_.ground_sigma_frac * std::fabs(g.speed_mps), p_.ground_sigma_floor_mps);
}

void SpeedFusion::learn_ratio(const GroundSpeedMeasurement& g) noexcept {
  if (g.speed_mps < p_.min_speed_mps) return;
  double w = 0.0;
  const auto at = g.timestamp_ns - static_cast<int64_t>(std::llround(g.latency_s * 1e9));
  if (!wheel_at(at, w) || w < 0.5 * p_.min_speed_mps) return;
  const double z = w / g.speed_mps;
  const double nu = z - f_;
  const double sg = ground_sigma(g);
  const double r = (p_.wheel_sigma_mps * p_.wheel_sigma_mps + f_ * f_ * sg * sg) /
                   (g.speed_mps * g.speed_mps);
  // The bound, or 4σ of the ratio where that is wider (slow: the wheel's ±0.1 m/s is ±20 % at
  // 0.5 m/s and is not a disagreement).
  const double gate = std::max(p_.disagreement_bound, kGateSigmas * std::sqrt(r + pf_));
  if (std::fabs(nu) > gate) {
    ++st_.ratio_rejected;
    last_ratio_out_ = true;
    return;
  }
  last_ratio_out_ = false;
  const double k = pf_ / (pf_ + r);
  f_ += k * nu;
  pf_ *= 1.0 - k;
  ++st_.ratio_updates;
}

const SpeedFusionState& SpeedFusion::update(double dt_s, const WheelSpeedMeasurement* wheel,
                                            const GroundSpeedMeasurement* ground) noexcept {
  const bool w_ok = wheel != nullptr && wheel->valid && std::isfinite(wheel->speed_mps);
  const bool g_ok = ground != nullptr && ground->valid && std::isfinite(ground->speed_mps) &&
                    std::isfinite(ground->latency_s);
  if (!std::isfinite(dt_s) || dt_s < 0.0) dt_s = 0.0;
  if (!initialised_) {
    if (!w_ok && !g_ok) return st_;
    initialised_ = true;
    v_ = g_ok ? std::fabs(ground->speed_mps) : std::fabs(wheel->speed_mps) / f_;
    a_ = 0.0;
    p00_ = p_.wheel_sigma_mps * p_.wheel_sigma_mps;
    p01_ = 0.0;
    p11_ = 1.0;
    dt_s = 0.0;
  }
  predict(dt_s);
  // f wanders with the distance travelled (stated growth: σ_f² += slip_q_per_m per metre).
  pf_ += p_.slip_q_per_m * std::fabs(v_) * dt_s;

  if (w_ok) {
    hist_[hist_head_] = {wheel->timestamp_ns, std::fabs(wheel->speed_mps)};
    hist_head_ = (hist_head_ + 1) % kHistory;
    hist_n_ = std::min(hist_n_ + 1, kHistory);
  }

  if (g_ok) {
    GroundSpeedMeasurement g = *ground;
    g.speed_mps = std::fabs(g.speed_mps);
    learn_ratio(g);
    st_.ground_seen = true;
    st_.ground_age_s = 0.0;
    st_.ground_source = g.source;
    ++st_.ground_updates;
  } else {
    st_.ground_age_s += dt_s;
  }
  const bool ground_live = st_.ground_seen && st_.ground_age_s <= kGroundLiveS;

  // Disagreement: the ratio has stayed beyond the bound (confirm), or within it (clear).
  if (ground_live && last_ratio_out_) {
    disagree_s_ += dt_s;
    agree_s_ = 0.0;
    if (disagree_s_ >= p_.disagreement_confirm_s) st_.disagreement = true;
  } else if (ground_live) {
    agree_s_ += dt_s;
    disagree_s_ = 0.0;
    if (agree_s_ >= p_.disagreement_clear_s) st_.disagreement = false;
  }

  if (g_ok) {
    const double sg = ground_sigma(*ground);
    correct(std::fabs(ground->speed_mps), -ground->latency_s, sg * sg);
  }
  // The wheel is left out while it disagrees with a live ground source (the rate follows the
  // ground speed), and also while a ratio beyond the bound waits for confirmation.
  const bool wheel_suspect = ground_live && (st_.disagreement || last_ratio_out_);
  if (w_ok && !wheel_suspect) {
    const double w = std::fabs(wheel->speed_mps);
    const double y = w / f_;
    const double sf = w * std::sqrt(pf_) / (f_ * f_);
    const double sw = p_.wheel_sigma_mps / f_;
    correct(y, 0.0, sw * sw + sf * sf);
  }
  if (v_ < 0.0) v_ = 0.0;

  st_.speed_mps = v_;
  st_.accel_mps2 = a_;
  st_.speed_sigma_mps = std::sqrt(std::max(p00_, 0.0));
  st_.wheel_factor = f_;
  st_.wheel_factor_sigma = std::sqrt(pf_);
  st_.slip = f_ / p_.wheel_calibration - 1.0;
  st_.dropout_warning = st_.ground_seen && st_.ground_age_s >= p_.dropout_warn_s;
  return st_;
}

WheelCalibrationLearner::WheelCalibrationLearner(double min_speed_mps, double min_distance_m,
                                                 double max_accel_mps2, double settle_s)
    : min_speed_mps_(min_speed_mps),
      min_distance_m_(min_distance_m),
      max_accel_mps2_(max_accel_mps2),
      settle_s_(settle_s),
      calm_s_(settle_s) {
  if (!std::isfinite(settle_s) || settle_s < 0.0) {
    throw std::invalid_argument("WheelCalibrationLearner: settle_s must be finite and >= 0");
  }
  if (!std::isfinite(max_accel_mps2) || !(max_accel_mps2 > 0.0)) {
    throw std::invalid_argument("WheelCalibrationLearner: max_accel_mps2 must be > 0");
  }
  if (!std::isfinite(min_speed_mps) || min_speed_mps < 0.0) {
    throw std::invalid_argument("WheelCalibrationLearner: min_speed_mps must be finite and >= 0");
  }
  if (!std::isfinite(min_distance_m) || !(min_distance_m > 0.0)) {
    throw std::invalid_argument("WheelCalibrationLearner: min_distance_m must be > 0");
  }
}

void WheelCalibrationLearner::add(double dt_s, double wheel_mps, bool wheel_valid,
                                  double ground_mps, bool ground_valid, double accel_mps2) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  if (!(std::fabs(accel_mps2) <= max_accel_mps2_)) {  // NaN too
    calm_s_ = 0.0;
    return;
  }
  calm_s_ += dt_s;
  if (calm_s_ < settle_s_) return;
  if (!wheel_valid || !ground_valid || !std::isfinite(wheel_mps) || !std::isfinite(ground_mps))
    return;
  if (std::fabs(ground_mps) < min_speed_mps_) return;
  wheel_m_ += std::fabs(wheel_mps) * dt_s;
  ground_m_ += std::fabs(ground_mps) * dt_s;
}

double WheelCalibrationLearner::factor() const noexcept {
  return ground_m_ > 0.0 ? wheel_m_ / ground_m_ : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace spray::control
