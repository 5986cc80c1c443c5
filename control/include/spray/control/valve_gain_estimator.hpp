#pragma once
// Online estimate of the valve's effective gain K_m for the delayed-state observer (002 eq. 3),
// from whole moves: a move is every period the model's dead zone lets the motor turn, from a
// valve at rest to a valve at rest again. Its travel, read from the filtered pressure through the
// map once the plant delay and the filters have settled, divided by what the model predicted,
// K_m·∫f_d(u)dt, is the ratio K_true/K_m at the voltages used. No delay enters the ratio: the
// move is complete at both ends. Nothing in a move's middle is used, so a rig's delay mismatch
// does not bias it.
//
// Why: the observer integrates K_m. On a rig 15 % faster than its model, x̂ reaches the set point
// when the valve is already 15 % of the step past it (robustness table: 10–35 % overshoot). Until
// the first move has been measured the observer integrates K_m·(1 + caution), so that the first
// move stops short rather than past the set point, and law 2 finishes it from the measurement.
// Moves across a nozzle-count change are not used (the map changes under them).
// No allocation; the class knows nothing of CAN or threads.

namespace spray::control {

struct ValveGainEstimatorParams {
  bool enabled = false;
  double caution_frac = 0.10;    // observer gain K_m·(1 + this) until the first measured move
  double limit_frac = 0.30;      // the estimate stays within K_m·[1 − limit, 1 + limit]
  double min_travel_deg = 1.0;   // moves predicted shorter than this are not used (noise)
  double settle_s = 0.35;        // rest after a move before its end is read: h_max(1+δ) + filters
  double blend = 0.5;            // weight of a new move's ratio against the estimate (log scale)
};

class ValveGainEstimator {
 public:
  // k_m_deg_per_vs: the model's K_m, which the ratio is taken against. Throws
  // std::invalid_argument naming the offending parameter.
  ValveGainEstimator(const ValveGainEstimatorParams& p, double k_m_deg_per_vs);

  // One loop period. f_v: the model's f_d(u) for the command applied in the period just ended
  // (002 eq. 2, volts); x_deg: the valve angle from the filtered pressure at the present nozzle
  // count (NaN when invalid); open_nozzles: the count the map was read at.
  void update(double f_v, double x_deg, int open_nozzles, double dt_s) noexcept;
  // Forget the move in progress (the law restarts), keep the estimate (a property of the rig).
  void restart() noexcept;

  // K_true/K_m: 1 until the first move is measured.
  double gain_scale() const noexcept { return scale_; }
  // What the observer integrates K_m by: gain_scale, times (1 + caution) until the first move.
  double observer_scale() const noexcept;
  int moves_measured() const noexcept { return moves_; }
  double last_ratio() const noexcept { return last_ratio_; }
  const ValveGainEstimatorParams& params() const noexcept { return p_; }

 private:
  ValveGainEstimatorParams p_;
  double k_m_ = 0.0;
  double scale_ = 1.0;
  double last_ratio_ = 0.0;
  int moves_ = 0;
  bool in_move_ = false;
  bool move_valid_ = false;
  double rest_s_ = 0.0;     // time since the motor last turned (model dead zone)
  double x_start_ = 0.0;
  double f_integral_ = 0.0;  // ∫f_d(u)dt over the move, V·s
  int nozzles_ = -1;
};

}  // namespace spray::control
