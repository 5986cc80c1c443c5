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

// Of an innovation of normalised square nis and variance s (a Gaussian's log-density).
double log_likelihood(double nis, double s) noexcept {
  return s > 0.0 ? -0.5 * (nis + std::log(2.0 * M_PI * s)) : 0.0;
}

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
  check(p_.wheel_noise_tau_s, "wheel_noise_tau_s", false);
  check(p_.manoeuvre_nis, "manoeuvre_nis", false);
  check(p_.manoeuvre_accel_mps2, "manoeuvre_accel_mps2", false);
  check(p_.dropout_slip_correlation_m, "dropout_slip_correlation_m", false);
  check(p_.dropout_slip_sigma, "dropout_slip_sigma", false);
  check(p_.slip_mean_distance_m, "slip_mean_distance_m", true);
  check(p_.knot_llr, "knot_llr", false);
  check(p_.knot_window_s, "knot_window_s", true);
  mu_ = p_.wheel_calibration;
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

void SpeedFusion::predict_into(double dt, double (&x)[3], double (&P)[3][3]) const noexcept {
  if (!(dt > 0.0)) return;
  // F = [[1, dt, 0], [0, 1, 0], [0, 0, φ]]; white jerk q on (v, a), n Gauss–Markov (φ = e^(−dt/τ)).
  const double q = p_.jerk_psd;
  const double phi = p_.wheel_noise_tau_s > 0.0 ? std::exp(-dt / p_.wheel_noise_tau_s) : 0.0;
  x[0] += x[1] * dt;
  x[2] *= phi;
  double F[3][3] = {{1.0, dt, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, phi}};
  double FP[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) FP[i][j] = F[i][0] * P[0][j] + F[i][1] * P[1][j] + F[i][2] * P[2][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P[i][j] = FP[i][0] * F[j][0] + FP[i][1] * F[j][1] + FP[i][2] * F[j][2];
  P[0][0] += q * dt * dt * dt / 3.0;
  P[0][1] += q * dt * dt / 2.0;
  P[1][0] += q * dt * dt / 2.0;
  P[1][1] += q * dt;
  if (p_.wheel_noise_tau_s > 0.0) {
    P[2][2] += p_.wheel_sigma_mps * p_.wheel_sigma_mps * (1.0 - phi * phi);
  }
}

void SpeedFusion::predict(double dt) noexcept { predict_into(dt, x_, P_); }

void SpeedFusion::remember_opening(int64_t t_ns, double var) noexcept {
  open_[open_head_] = {t_ns, var};
  open_head_ = (open_head_ + 1) % open_.size();
  open_n_ = std::min(open_n_ + 1, open_.size());
}

void SpeedFusion::open_acceleration(int64_t t_ns, double var) noexcept {
  if (!(var > 0.0) || !std::isfinite(var)) return;
  remember_opening(t_ns, var);
  P_[1][1] += var;
}

void SpeedFusion::predict_span(int64_t t0, int64_t t1, double (&x)[3], double (&P)[3][3]) const noexcept {
  int64_t at = t0;
  for (std::size_t i = open_n_; i-- > 0;) {  // oldest first
    const Opening& o = open_[(open_head_ + open_.size() - 1 - i) % open_.size()];
    if (o.t_ns <= at || o.t_ns > t1) continue;
    predict_into(static_cast<double>(o.t_ns - at) * 1e-9, x, P);
    P[1][1] += o.var;
    at = o.t_ns;
  }
  predict_into(static_cast<double>(t1 - at) * 1e-9, x, P);
}

double SpeedFusion::correct_into(double y, double h1, double h2, double r, double (&x)[3],
                                 double (&P)[3][3], double* s_out) noexcept {
  const double h[3] = {1.0, h1, h2};
  double ph[3];
  for (int i = 0; i < 3; ++i) ph[i] = P[i][0] * h[0] + P[i][1] * h[1] + P[i][2] * h[2];
  const double s = h[0] * ph[0] + h[1] * ph[1] + h[2] * ph[2] + r;
  if (s_out != nullptr) *s_out = s;
  if (!(s > 0.0)) return 0.0;
  const double innov = y - (x[0] + h1 * x[1] + h2 * x[2]);
  for (int i = 0; i < 3; ++i) x[i] += ph[i] / s * innov;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P[i][j] -= ph[i] * ph[j] / s;
  return innov * innov / s;
}

void SpeedFusion::correct_ground(const GroundSpeedMeasurement& g, double r) noexcept {
  // A manoeuvre opens σ_a before the correction that revealed it (the same measurement then
  // moves a by a useful amount).
  const auto open_if_manoeuvre = [&](const double (&x)[3], double (&P)[3][3], double h1) {
    if (!(p_.manoeuvre_nis > 0.0)) return;
    const double s = P[0][0] + 2.0 * h1 * P[0][1] + h1 * h1 * P[1][1] + r;
    const double nu = g.speed_mps - (x[0] + h1 * x[1]);
    if (s > 0.0 && nu * nu / s > p_.manoeuvre_nis) {
      P[1][1] += p_.manoeuvre_accel_mps2 * p_.manoeuvre_accel_mps2;
      ++st_.manoeuvres;
    }
  };
  const auto lat_ns = static_cast<int64_t>(std::llround(g.latency_s * 1e9));
  const int64_t t_ref = g.timestamp_ns - lat_ns;
  // The newest snapshot at or before t_ref (newest first).
  std::size_t k = kHistory;  // age index: 0 = newest
  for (std::size_t i = 0; i < snap_n_; ++i) {
    if (snap_[(snap_head_ + kHistory - 1 - i) % kHistory].t_ns <= t_ref) {
      k = i;
      break;
    }
  }
  const bool live = lat_ns <= 0 || k == kHistory;
  gp_[gp_head_] = {t_ref, g.speed_mps, r, live};
  gp_head_ = (gp_head_ + 1) % gp_.size();
  gp_n_ = std::min(gp_n_ + 1, gp_.size());
  if (live) {
    // No latency, or older than the history: at the current state, v(t − L) ≈ v − a·L.
    open_if_manoeuvre(x_, P_, -g.latency_s);
    double sv = 0.0;
    const double nis = correct_into(g.speed_mps, -g.latency_s, 0.0, r, x_, P_, &sv);
    st_.ground_loglik = log_likelihood(nis, sv);
    return;
  }
  // Back to the frame before t_ref (as it was before that frame), that frame, the correction at
  // t_ref, then the frames since (oldest first): bridging the latency with the wheel, or not.
  const Snapshot& base = snap_[(snap_head_ + kHistory - 1 - k) % kHistory];
  double x[3] = {base.x[0], base.x[1], base.x[2]};
  double P[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P[i][j] = base.P[i][j];
  if (base.used) correct_into(base.y, 0.0, base.hn, base.r, x, P);
  predict_span(base.t_ns, t_ref, x, P);
  open_if_manoeuvre(x, P, 0.0);
  double sv = 0.0;
  const double nis = correct_into(g.speed_mps, 0.0, 0.0, r, x, P, &sv);
  st_.ground_loglik = log_likelihood(nis, sv);
  int64_t at = t_ref;
  for (std::size_t i = k; i-- > 0;) {
    Snapshot& sn = snap_[(snap_head_ + kHistory - 1 - i) % kHistory];
    predict_span(at, sn.t_ns, x, P);
    at = sn.t_ns;
    for (int a = 0; a < 3; ++a) sn.x[a] = x[a];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) sn.P[a][b] = P[a][b];
    if (sn.used && p_.wheel_bridges_latency) correct_into(sn.y, 0.0, sn.hn, sn.r, x, P);
  }
  const int64_t newest = snap_[(snap_head_ + kHistory - 1) % kHistory].t_ns;
  predict_span(at, newest + static_cast<int64_t>(std::llround(since_snap_s_ * 1e9)), x, P);
  for (int a = 0; a < 3; ++a) x_[a] = x[a];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) P_[a][b] = P[a][b];
  ++st_.replays;
}

double SpeedFusion::replay_from(std::size_t k, double var, bool write, double* prefix) noexcept {
  Snapshot& base = snap_[(snap_head_ + kHistory - 1 - k) % kHistory];
  double x[3] = {base.x[0], base.x[1], base.x[2]};
  double P[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P[i][j] = base.P[i][j];
  P[1][1] += var;
  if (write) base.P[1][1] += var;
  const auto step = [&](double y, double h2, double r, double& sum) {
    double s = 0.0;
    const double nis = correct_into(y, 0.0, h2, r, x, P, &s);
    sum += log_likelihood(nis, s);
  };
  double sum = 0.0;
  if (base.used) step(base.y, base.hn, base.r, sum);
  int64_t at = base.t_ns;
  // Ground corrections at or after the base frame (the base snapshot holds those before it).
  // At the same instant as a frame, a live correction came before it, a replayed one after.
  const auto before = [](const GroundPoint& q, int64_t t) {
    return q.t_ns < t || (q.t_ns == t && q.before_frame);
  };
  std::size_t gi = gp_n_;  // age index + 1 of the next ground point to apply (oldest first)
  while (gi > 0 && before(gp_[(gp_head_ + gp_.size() - gi) % gp_.size()], base.t_ns)) --gi;
  const auto ground_until = [&](int64_t t_end, bool inclusive) {
    while (gi > 0) {
      const GroundPoint& q = gp_[(gp_head_ + gp_.size() - gi) % gp_.size()];
      if (!(inclusive ? q.t_ns <= t_end : before(q, t_end))) break;
      predict_span(at, q.t_ns, x, P);
      at = q.t_ns;
      step(q.y, 0.0, q.r, sum);
      --gi;
    }
  };
  for (std::size_t i = k; i-- > 0;) {
    Snapshot& sn = snap_[(snap_head_ + kHistory - 1 - i) % kHistory];
    ground_until(sn.t_ns, false);
    if (prefix != nullptr) prefix[i] = sum;
    predict_span(at, sn.t_ns, x, P);
    at = sn.t_ns;
    if (write) {
      for (int a = 0; a < 3; ++a) sn.x[a] = x[a];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) sn.P[a][b] = P[a][b];
    }
    if (sn.used) step(sn.y, sn.hn, sn.r, sum);
  }
  const int64_t now = snap_[(snap_head_ + kHistory - 1) % kHistory].t_ns +
                      static_cast<int64_t>(std::llround(since_snap_s_ * 1e9));
  ground_until(now, true);
  predict_span(at, now, x, P);
  if (write) {
    for (int a = 0; a < 3; ++a) x_[a] = x[a];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) P_[a][b] = P[a][b];
  }
  return sum;
}

void SpeedFusion::detect_knot() noexcept {
  // GLR (Willsky & Jones 1976): the jump's instant that best explains the measurements since it,
  // against none; a knot only after the last one found.
  const double var = p_.manoeuvre_accel_mps2 * p_.manoeuvre_accel_mps2;
  if (snap_n_ < 2 || !(var > 0.0)) return;
  const int64_t newest = snap_[(snap_head_ + kHistory - 1) % kHistory].t_ns;
  const auto window = static_cast<int64_t>(p_.knot_window_s * 1e9);
  std::size_t n = 0;  // candidates: the wheel frames within the window, after the last knot
  while (n < snap_n_) {
    const int64_t t = snap_[(snap_head_ + kHistory - 1 - n) % kHistory].t_ns;
    if (newest - t > window || (st_.knots > 0 && t <= st_.last_knot_ns)) break;
    ++n;
  }
  if (n == 0) return;
  // No jump: one replay from the oldest candidate, split at each newer one (the snapshots are
  // that filter's states, so its sum from snapshot k on is the replay from k's).
  double prefix[kHistory] = {};
  const double total = replay_from(n - 1, 0.0, false, prefix);
  prefix[n - 1] = 0.0;
  double best = p_.knot_llr;
  std::size_t best_k = kHistory;
  for (std::size_t k = 0; k < n; ++k) {
    const double gain = replay_from(k, var, false) - (total - prefix[k]);
    if (gain > best) {
      best = gain;
      best_k = k;
    }
  }
  if (best_k == kHistory) return;
  replay_from(best_k, var, true);  // opens σ_a in that snapshot; later replays pass it
  st_.last_knot_ns = snap_[(snap_head_ + kHistory - 1 - best_k) % kHistory].t_ns;
  remember_opening(st_.last_knot_ns, var);
  ++st_.knots;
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

void SpeedFusion::learn_mean(double ds_m) noexcept {
  // μ̂: the distance-weighted mean of f̂ over what was learnt, a running mean over
  // slip_mean_distance_m once that far (the slip's long-run mean, not its last value).
  if (!(ds_m > 0.0)) return;
  mu_m_ = std::min(mu_m_ + ds_m, p_.slip_mean_distance_m);
  mu_ += (f_ - mu_) * ds_m / mu_m_;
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
    x_[0] = g_ok ? std::fabs(ground->speed_mps) : std::fabs(wheel->speed_mps) / f_;
    x_[1] = x_[2] = 0.0;
    P_[0][0] = p_.wheel_sigma_mps * p_.wheel_sigma_mps;
    P_[1][1] = 1.0;
    P_[2][2] = p_.wheel_noise_tau_s > 0.0 ? p_.wheel_sigma_mps * p_.wheel_sigma_mps : 0.0;
    dt_s = 0.0;
  }
  predict(dt_s);
  since_snap_s_ += dt_s;
  const double ds = std::fabs(x_[0]) * dt_s;
  const bool silent = st_.ground_seen && st_.ground_age_s + dt_s > kGroundLiveS && !g_ok;
  if (silent && p_.dropout_slip_correlation_m > 0.0) {
    // Gauss–Markov in distance over ds (exact in steps): the least-squares prediction of f and
    // its variance; μ̂ is held (it learns only from ground measurements).
    const double phi = std::exp(-ds / p_.dropout_slip_correlation_m);
    const double s_inf = p_.dropout_slip_sigma * p_.dropout_slip_sigma;
    f_ = mu_ + (f_ - mu_) * phi;
    pf_ = pf_ * phi * phi + s_inf * (1.0 - phi * phi);
  } else {
    // f wanders with the distance travelled (stated growth: σ_f² += slip_q_per_m per metre).
    pf_ += p_.slip_q_per_m * ds;
  }
  if (!silent) since_ratio_m_ += ds;  // the distance the next learnt f̂ stands for in μ̂

  if (w_ok) {
    hist_[hist_head_] = {wheel->timestamp_ns, std::fabs(wheel->speed_mps)};
    hist_head_ = (hist_head_ + 1) % kHistory;
    hist_n_ = std::min(hist_n_ + 1, kHistory);
  }

  if (g_ok) {
    GroundSpeedMeasurement g = *ground;
    g.speed_mps = std::fabs(g.speed_mps);
    const uint64_t learnt = st_.ratio_updates;
    learn_ratio(g);
    if (st_.ratio_updates != learnt) {
      learn_mean(since_ratio_m_);
      since_ratio_m_ = 0.0;
    }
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
    GroundSpeedMeasurement g = *ground;
    g.speed_mps = std::fabs(g.speed_mps);
    correct_ground(g, sg * sg);
    last_latency_s_ = g.latency_s;
  }
  // The wheel is left out while it disagrees with a live ground source (the rate follows the
  // ground speed), and also while a ratio beyond the bound waits for confirmation.
  const bool wheel_suspect = ground_live && (st_.disagreement || last_ratio_out_);
  if (w_ok) {
    const double w = std::fabs(wheel->speed_mps);
    const double y = w / f_;
    const double sf = w * std::sqrt(pf_) / (f_ * f_);
    // Coloured: wheel / f̂ = v + n / f̂ (+ a small white part); white: wheel / f̂ = v + e.
    const bool coloured = p_.wheel_noise_tau_s > 0.0;
    const double sw = (coloured ? kWheelWhiteMps : p_.wheel_sigma_mps) / f_;
    const double hn = coloured ? 1.0 / f_ : 0.0;
    const double r = sw * sw + sf * sf;
    // The state before this frame is kept (a late ground speed goes back to it). Without the
    // wheel bridging a late source's latency, the frame waits for the ground speed that covers it.
    Snapshot& sn = snap_[snap_head_];
    sn.t_ns = wheel->timestamp_ns;
    for (int i = 0; i < 3; ++i) sn.x[i] = x_[i];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) sn.P[i][j] = P_[i][j];
    const bool wait = !p_.wheel_bridges_latency && ground_live && last_latency_s_ > 0.0;
    if (!wheel_suspect && !wait) correct_into(y, 0.0, hn, r, x_, P_);
    sn.y = y;
    sn.hn = hn;
    sn.r = r;
    sn.used = !wheel_suspect;
    snap_head_ = (snap_head_ + 1) % kHistory;
    snap_n_ = std::min(snap_n_ + 1, kHistory);
    since_snap_s_ = 0.0;
  }
  if (g_ok && p_.knot_llr > 0.0 && !wheel_suspect) detect_knot();
  if (x_[0] < 0.0) x_[0] = 0.0;

  st_.speed_mps = x_[0];
  st_.accel_mps2 = x_[1];
  st_.speed_sigma_mps = std::sqrt(std::max(P_[0][0], 0.0));
  st_.wheel_factor = f_;
  st_.wheel_factor_sigma = std::sqrt(pf_);
  st_.slip = f_ / p_.wheel_calibration - 1.0;
  st_.slip_mean = mu_ / p_.wheel_calibration - 1.0;
  st_.dropout_warning = st_.ground_seen && st_.ground_age_s >= p_.dropout_warn_s;
  return st_;
}

SpeedFusionParams SpeedFusionBank::wandering(const SpeedFusionParams& p) {
  SpeedFusionParams w = p;
  if (p.wandering_jerk_psd > 0.0) w.jerk_psd = p.wandering_jerk_psd;
  return w;
}

SpeedFusionBank::SpeedFusionBank(const SpeedFusionParams& params)
    : straight_(params), wandering_(wandering(params)), two_(params.wandering_jerk_psd > 0.0) {
  check(params.wandering_jerk_psd, "wandering_jerk_psd", false);
  if (!(params.model_forgetting > 0.0 && params.model_forgetting < 1.0)) {
    throw std::invalid_argument("SpeedFusionParams.model_forgetting must lie within (0, 1)");
  }
  st_ = straight_.state();
}

void SpeedFusionBank::open_acceleration(int64_t t_ns, double var) noexcept {
  straight_.open_acceleration(t_ns, var);
  if (two_) wandering_.open_acceleration(t_ns, var);
}

const SpeedFusionState& SpeedFusionBank::update(double dt_s, const WheelSpeedMeasurement* wheel,
                                                const GroundSpeedMeasurement* ground) noexcept {
  const uint64_t seen = straight_.state().ground_updates;
  const SpeedFusionState& a = straight_.update(dt_s, wheel, ground);
  st_ = a;
  if (!two_) return st_;
  const SpeedFusionState& b = wandering_.update(dt_s, wheel, ground);
  if (a.ground_updates != seen) {
    const double lam = straight_.params().model_forgetting;
    score_s_ = lam * score_s_ + a.ground_loglik;
    score_w_ = lam * score_w_ + b.ground_loglik;
  }
  const double m = std::max(score_s_, score_w_);
  const double es = std::exp(score_s_ - m), ew = std::exp(score_w_ - m);
  const double w = es / (es + ew);
  st_.straight_weight = w;
  st_.speed_mps = w * a.speed_mps + (1.0 - w) * b.speed_mps;
  st_.accel_mps2 = w * a.accel_mps2 + (1.0 - w) * b.accel_mps2;
  // The mixture's spread: each model's variance and its distance from the mean.
  const double da = a.speed_mps - st_.speed_mps, db = b.speed_mps - st_.speed_mps;
  st_.speed_sigma_mps = std::sqrt(w * (a.speed_sigma_mps * a.speed_sigma_mps + da * da) +
                                  (1.0 - w) * (b.speed_sigma_mps * b.speed_sigma_mps + db * db));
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
