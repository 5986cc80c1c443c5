#pragma once
// Wheel speed and a ground-based speed (radar, GNSS over CAN or gpsd) fused into one estimate of
// the true ground speed, with an online estimate of the wheel's factor (slip × calibration).
// - The wheel is fast (every frame, no latency) but biased: wheel = true · f, f = (1 + slip) · cal.
// - The ground source is unbiased (up to its mounting) but may be late (GNSS 0.1–0.2 s) and drop
//   out (radar over water, GNSS fix loss).
// Two Kalman filters:
// 1. f, a random walk over distance travelled (slip changes with the soil, not with time):
//    z = wheel(t_g − latency) / ground(t_g), the wheel taken from a short history at the instant
//    the ground measurement refers to.
// 2. (v, a), constant acceleration with white jerk; measured by wheel / f̂ (its variance includes
//    f̂'s uncertainty, so the wheel counts for less while f̂ is unsure) and by the ground speed
//    through H = [1, −latency] (v(t − L) ≈ v − a·L).
// On a ground dropout the estimate carries on from the wheel and f̂: held, its variance growing by
// slip_q_per_m per metre, or (dropout_slip_correlation_m > 0) predicted as a Gauss–Markov process
// in distance, relaxing toward its learnt mean; the (v, a) filter sees a growing wheel variance.
// A ratio z farther than disagreement_bound from f̂ (wheel spin, a radar blocked by crop) is not
// learnt from; sustained for disagreement_confirm_s it raises `disagreement`, and while raised
// the wheel is left out: the estimate follows the ground speed.
// Magnitudes only (the caller keeps the direction). Pure: no clocks, no allocation in update().
#include <array>
#include <cstdint>

namespace spray::control {

enum class GroundSpeedSourceKind : uint8_t { None, Radar, Gnss, MachineSelected };
const char* to_string(GroundSpeedSourceKind k) noexcept;

// One ground-speed measurement, whatever carried it (a CAN PGN, gpsd).
struct GroundSpeedMeasurement {
  double speed_mps = 0.0;   // magnitude
  int64_t timestamp_ns = 0; // receive time on the caller's clock
  double latency_s = 0.0;   // the speed refers to timestamp − latency
  double sigma_mps = 0.0;   // 1σ of this measurement (gpsd's eps, a source's spec); 0: the params'
  GroundSpeedSourceKind source = GroundSpeedSourceKind::None;
  bool valid = false;       // ISO 11783-7 NA/error, stale or from a wrong address: false
};

struct WheelSpeedMeasurement {
  double speed_mps = 0.0;   // magnitude, as the wheel sensor reports it
  int64_t timestamp_ns = 0;
  bool valid = false;
};

struct SpeedFusionParams {
  double wheel_calibration = 1.0;   // the wheel's factor with no slip (learnt, or the 100 m drive)
  double wheel_sigma_mps = 0.06;    // σ of a wheel frame (soil noise ±0.1 m/s uniform ≈ 0.058)
  double ground_sigma_frac = 0.003; // σ of a ground frame, fraction of the speed (radar ≈ 0.2–0.5 %)
  double ground_sigma_floor_mps = 0.01;
  double jerk_psd = 0.2;            // (v, a) filter: white-jerk density, m²/s⁵
  double slip_q_per_m = 2e-5;       // variance added to f per metre travelled (slip wanders)
  double initial_slip_sigma = 0.05; // σ of f before the first ground measurement
  double min_speed_mps = 0.5;       // below this f is not learnt (the ratio is all noise)
  double dropout_warn_s = 2.0;      // ground silent this long (after it was seen): warning
  double disagreement_bound = 0.12; // |z − f̂| beyond this (or 4σ of z, if wider) is a disagreement
  double disagreement_confirm_s = 0.3;
  double disagreement_clear_s = 1.0;
  // Coloured wheel noise and manoeuvres (tuning seeds: docs/speed.md).
  double wheel_noise_tau_s = 0.2;     // soil noise correlation time; 0: white (σ wheel_sigma_mps)
  double manoeuvre_nis = 5.0;         // ground innovation² / its variance above this: manoeuvre; 0: off
  double manoeuvre_accel_mps2 = 0.6;  // σ added to a then (and at a detected knot)
  // A knot (a jump of the acceleration: a ramp's start or end) detected by a generalised
  // likelihood ratio over the measurements since each candidate instant (Willsky & Jones, IEEE
  // TAC 1976): at each ground frame, for every wheel frame within knot_window_s, the filter is
  // replayed from there with σ_a opened by manoeuvre_accel_mps2; the best instant whose
  // log-likelihood gain exceeds knot_llr is taken as a knot, the filter continues from that
  // replay. Between knots the acceleration wanders only by jerk_psd. 0: off.
  double knot_llr = 0.0;
  double knot_window_s = 1.5;
  // Two models of the speed (SpeedFusionBank): this one, and the same with wandering_jerk_psd
  // for a speed that wanders smoothly; weighted by the likelihood of their ground innovations,
  // each frame's past weighed by model_forgetting. 0: this model alone.
  double wandering_jerk_psd = 0.0;
  double model_forgetting = 0.95;
  // A late ground source: the wheel frames within its latency correct the current speed (true),
  // or wait for the ground speed that covers them, the latency bridged by the model alone.
  bool wheel_bridges_latency = true;
  // Slip predicted over a ground silence (the slip is Gauss–Markov over distance, correlation
  // length L): f̂ relaxes toward μ̂, a slow running mean of the learnt f̂, as the least-squares
  // predictor f̂(s0 + Δs) = μ̂ + (f̂(s0) − μ̂)·e^(−Δs/L), and σ_f² → P0·e^(−2Δs/L) +
  // σ_∞²(1 − e^(−2Δs/L)) instead of growing by slip_q_per_m per metre. 0: hold the last f̂.
  double dropout_slip_correlation_m = 0.0;  // L
  double dropout_slip_sigma = 0.03;         // σ_∞ of f (the slip's spread × calibration)
  double slip_mean_distance_m = 100.0;      // μ̂: mean of f̂ over the distance learnt, up to this
};

struct SpeedFusionState {
  double speed_mps = 0.0;        // fused true-speed estimate
  double accel_mps2 = 0.0;
  double speed_sigma_mps = 0.0;  // 1σ of speed_mps
  double wheel_factor = 1.0;     // f̂ = (1 + slip) · calibration
  double wheel_factor_sigma = 0.0;
  double slip = 0.0;             // f̂ / calibration − 1
  bool ground_seen = false;      // a valid ground measurement arrived at least once
  double ground_age_s = 0.0;     // since the last valid ground measurement
  GroundSpeedSourceKind ground_source = GroundSpeedSourceKind::None;  // of the last one
  bool dropout_warning = false;  // ground_seen and silent for dropout_warn_s
  bool disagreement = false;     // wheel and ground disagree beyond the bound
  uint64_t ground_updates = 0, ratio_updates = 0, ratio_rejected = 0;
  uint64_t manoeuvres = 0;       // ground innovations that opened σ_a
  uint64_t replays = 0;          // ground corrections made at their instant, frames replayed
  double ground_loglik = 0.0;    // log-likelihood of the last ground speed (at its instant)
  uint64_t knots = 0;            // knots detected (knot_llr)
  double straight_weight = 1.0;  // SpeedFusionBank: the first model's weight (1: it alone)
  int64_t last_knot_ns = 0;      // the instant the last one was put at (a wheel frame's)
  double slip_mean = 0.0;        // μ̂ / calibration − 1: the long-run slip a silence relaxes to
};

class SpeedFusion {
 public:
  // Throws std::invalid_argument naming the parameter.
  explicit SpeedFusion(const SpeedFusionParams& params);

  // One step of dt_s. `wheel`/`ground`: a frame that is new this step, else null.
  const SpeedFusionState& update(double dt_s, const WheelSpeedMeasurement* wheel,
                                 const GroundSpeedMeasurement* ground) noexcept;
  const SpeedFusionState& state() const noexcept { return st_; }
  const SpeedFusionParams& params() const noexcept { return p_; }
  // The wheel speed at t_ns from the frames seen (linear between two, the newest after them);
  // false when t_ns is older than the history (≈ 3 s) or no frame came yet.
  bool wheel_at(int64_t t_ns, double& v) const noexcept;
  // A jump of the acceleration at t_ns (now or just before), of variance var (m²/s⁴): σ_a
  // opened there, and again when a late ground speed replays past t_ns. A diagnosis: with the
  // simulated profile's knots it is the filter that knows where a ramp starts and ends.
  void open_acceleration(int64_t t_ns, double var) noexcept;

 private:
  struct WheelPoint {
    int64_t t_ns = 0;
    double v = 0.0;
  };
  static constexpr std::size_t kHistory = 32;  // ≥ 3 s of 100 ms wheel frames
  static constexpr double kGroundLiveS = 0.35;
  static constexpr double kGateSigmas = 4.0;  // ground older than this no longer vetoes the wheel
  struct Snapshot {  // the filter just before a wheel frame, and that frame, to go back to
    int64_t t_ns = 0;
    double x[3] = {0, 0, 0};
    double P[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    double y = 0.0, hn = 0.0, r = 0.0;  // the wheel correction made there
    bool used = false;                  // false: the wheel was left out (suspect)
  };
  static constexpr double kWheelWhiteMps = 0.01;  // white part of a wheel frame besides n
  void predict(double dt_s) noexcept;
  void predict_into(double dt_s, double (&x)[3], double (&P)[3][3]) const noexcept;
  // t0 → t1, σ_a opened at each opening within (t0, t1].
  void predict_span(int64_t t0_ns, int64_t t1_ns, double (&x)[3], double (&P)[3][3]) const noexcept;
  struct Opening {
    int64_t t_ns = 0;
    double var = 0.0;
  };
  std::array<Opening, 8> open_{};
  std::size_t open_n_ = 0, open_head_ = 0;
  void remember_opening(int64_t t_ns, double var) noexcept;  // for the replays past t_ns
  struct GroundPoint {  // a ground correction made at its instant, for the knot test's replays
    int64_t t_ns = 0;
    double y = 0.0, r = 0.0;
    bool before_frame = false;  // made live, before a wheel frame of the same instant
  };
  std::array<GroundPoint, 32> gp_{};
  std::size_t gp_n_ = 0, gp_head_ = 0;
  // From the snapshot of age k (0 newest), with `var` added to σ_a² there: every wheel frame and
  // ground correction since, to now; the log-likelihood of those measurements. write: the
  // snapshots and the current state become this replay's. prefix (size kHistory): for each newer
  // snapshot i, the log-likelihood of the measurements before it (to split one replay's sum).
  double replay_from(std::size_t k, double var, bool write, double* prefix = nullptr) noexcept;
  void detect_knot() noexcept;
  // H = [1, h1, h2]; returns the innovation's normalised square, and its variance in *s.
  static double correct_into(double y, double h1, double h2, double r, double (&x)[3],
                             double (&P)[3][3], double* s = nullptr) noexcept;
  void correct_ground(const GroundSpeedMeasurement& g, double r) noexcept;
  void learn_ratio(const GroundSpeedMeasurement& g) noexcept;
  double ground_sigma(const GroundSpeedMeasurement& g) const noexcept;

  SpeedFusionParams p_;
  SpeedFusionState st_{};
  bool initialised_ = false;
  double x_[3] = {0, 0, 0};  // v, a, n
  double P_[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  std::array<Snapshot, kHistory> snap_{};
  std::size_t snap_n_ = 0, snap_head_ = 0;
  double since_snap_s_ = 0.0;  // predicted since the newest snapshot
  double last_latency_s_ = 0.0;  // of the last ground measurement
  double f_ = 1.0, pf_ = 0.0;
  double disagree_s_ = 0.0, agree_s_ = 0.0;
  bool last_ratio_out_ = false;  // the last ratio was beyond the disagreement bound
  std::array<WheelPoint, kHistory> hist_{};
  std::size_t hist_n_ = 0, hist_head_ = 0;
  double mu_ = 1.0, mu_m_ = 0.0;  // μ̂ and the distance it has been learnt over
  double since_ratio_m_ = 0.0;     // travelled (not silent) since the last learnt ratio
  void learn_mean(double ds_m) noexcept;
};

// Multiple-model adaptive estimation (Magill, IEEE TAC 1965; Maybeck, Stochastic Models,
// Estimation and Control vol. 2 §10.4): the speed fusion with jerk_psd (straight between knots)
// and with wandering_jerk_psd (a speed that wanders smoothly), run side by side on the same
// frames. Each ground speed's log-likelihood in each model adds to that model's score, the older
// scores decaying by model_forgetting per frame, so the weights follow the driving. The speed
// and the acceleration are the weighted means; the slip, the dropout and the disagreement are
// the same in both (they do not depend on the speed model). Pure, no allocation in update().
class SpeedFusionBank {
 public:
  explicit SpeedFusionBank(const SpeedFusionParams& params);
  const SpeedFusionState& update(double dt_s, const WheelSpeedMeasurement* wheel,
                                 const GroundSpeedMeasurement* ground) noexcept;
  const SpeedFusionState& state() const noexcept { return st_; }
  const SpeedFusionParams& params() const noexcept { return straight_.params(); }
  bool wheel_at(int64_t t_ns, double& v) const noexcept { return straight_.wheel_at(t_ns, v); }
  void open_acceleration(int64_t t_ns, double var) noexcept;
  bool two_models() const noexcept { return two_; }

 private:
  static SpeedFusionParams wandering(const SpeedFusionParams& p);
  SpeedFusion straight_, wandering_;
  bool two_;
  double score_s_ = 0.0, score_w_ = 0.0;
  SpeedFusionState st_{};
};

// Learns the wheel's calibration factor (wheel distance per true metre) from a run with a ground
// source: the ratio of the distances both measured over the same stretch (the wheel as it was
// when the ground speed was measured), counted only while both are fresh, the vehicle moves
// faster than min_speed_mps and holds its speed: nothing counts from a cycle with |a| above
// max_accel_mps2 until settle_s after the last one (a ramp's ends, where the sources' sampling
// differs most). The gate is far above the estimate's noise (≈ 0.07 m/s² with a GNSS), so it
// does not pick cycles by that noise, which would bias the ratio. On hard ground (no slip) this
// is the "drive 100 m" calibration without the measured 100 m.
class WheelCalibrationLearner {
 public:
  explicit WheelCalibrationLearner(double min_speed_mps = 0.5, double min_distance_m = 100.0,
                                   double max_accel_mps2 = 0.3, double settle_s = 1.0);
  // Both speeds over dt_s, and the acceleration; either speed invalid: nothing counts.
  void add(double dt_s, double wheel_mps, bool wheel_valid, double ground_mps, bool ground_valid,
           double accel_mps2 = 0.0) noexcept;
  double wheel_distance_m() const noexcept { return wheel_m_; }
  double ground_distance_m() const noexcept { return ground_m_; }
  bool done() const noexcept { return ground_m_ >= min_distance_m_; }
  // wheel / ground distance; NaN before any ground distance.
  double factor() const noexcept;

 private:
  double min_speed_mps_, min_distance_m_, max_accel_mps2_, settle_s_;
  double calm_s_ = 0.0;  // since |a| was last above max_accel_mps2
  double wheel_m_ = 0.0, ground_m_ = 0.0;
};

}  // namespace spray::control
