#pragma once
// The two sliding-mode laws of paper 002 for Rig A (integrating DC-motor valve with dead zone and
// direction-dependent delay). Both own a delayed-state observer (002 eq. 3) and output a motor
// voltage. Sliding surface s = x̂ − x̂_d (eq. 5), x̂_d from the set point through the inverse map.
//   law 1 "smc1" (eq. 4):      u = −(1/K_m)(u_d sign(s) + a s)
//   law 2 "smc2" (eq. 16/19):  u = −(1/K_m)(E (x(t−h) − x̂(t−ĥ)) + u_d sign(s) + a s)
// Chattering trade-off: with boundary_layer_deg = 0 (the paper) sign(s) switches every cycle at
// 1 kHz once on the surface; with u_d/K_m below the dead zone that chatter is absorbed by the
// valve (but leaves an offset band), above it the motor buzzes. A boundary layer φ > 0 replaces
// sign(s) by sat(s/φ): no chatter, but inside |s| < φ the command is proportional and falls into
// the dead zone sooner, so the valve stops in a wider band (steady offset grows with φ).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spray/control/delayed_state_observer.hpp"
#include "spray/control/pressure_controller.hpp"
#include "spray/control/valve_gain_estimator.hpp"
#include "spray/control/valve_map.hpp"

namespace spray::control {

struct SlidingModeParams {
  // K_m, c0, c1, E, ĥ (fixed or h_hat_open_s/h_hat_close_s + follow_direction), h_max, dt.
  DelayedStateObserverParams observer{};
  ValveMapParams map{};
  double a_per_s = 5.85;           // a, 002 §6
  double u_d_v = 4.0;              // u_d, 002 Table 1
  double u_max_v = 12.0;           // saturation ±u_max (rigs.md: 12 V rig)
  double boundary_layer_deg = 0.0; // φ; 0 = pure sign() as in the paper
  // Rest band, so that the valve rests when nothing needs correcting. Once the law has reached
  // the surface (s changed sign while driving, or |s| is within rest_enter_pct of p_set through
  // the map) it commands 0 V: the motor stops inside its dead zone and the observer integrates
  // nothing. It drives again once |s| stands for more than rest_release_pct of p_set. s is the
  // delay-free observer error, so resting on it does not wait out the plant delay, and law 2's
  // E-term keeps correcting x̂ from the measurement meanwhile: a real drift, a section change or
  // a set-point move wakes the law. Percentages, not degrees, because the map's slope doubles
  // between 2 and 6 bar. 0 = off (the paper: sign(s) switches every cycle on the surface).
  double rest_enter_pct = 0.0;
  double rest_release_pct = 0.0;
  // ... but never less than this many bar: near the nozzle window's 1 bar floor 0.6 % is below
  // what the transducer's noise moves x̂ by, and the law would wake on noise.
  double rest_release_min_bar = 0.0;
  // Law 2 only: first-order low-pass on the E-term as it enters u (the observer itself is still
  // corrected by the unfiltered term). With the observer on the raw pressure, the transducer's
  // white noise reaches u through E·(x − x̂) sample by sample: at E = 3 that alone drives the
  // command by ≈ 160 V/s of total variation whenever the law drives. 0 = off (the paper).
  double correction_lowpass_hz = 0.0;
  // Tracking term: the paper's laws regulate to a constant x̂_d; with a moving set point (the
  // ground speed ramps) s lags by what u_d·sign(s) + a·s needs to move the valve. Adding the
  // set point's own rate, u += ẋ̂_d/K_m (low-passed at this frequency, since x̂_d steps on each
  // 100 ms speed frame), makes s → 0 on a ramp too. While |ẋ̂_d| exceeds rest_min_rate_deg_s the
  // law does not rest. 0 = off (the paper).
  double setpoint_rate_lowpass_hz = 0.0;
  double rest_min_rate_deg_s = 0.2;
  // While the set point moves (|ẋ̂_d| > rest_min_rate_deg_s): the tracking term through the dead
  // zone's inverse, ẋ̂_d/K_m + c0·sign(ẋ̂_d), so that the valve runs at the set point's rate on its
  // own, and a boundary layer this wide on the switching term, so that the law trims that speed
  // instead of flipping ±u_d/K_m around it (on a speed ramp the motor otherwise pulses between
  // rest and drive: most of the field pass's total variation). 0 = as elsewhere on the surface.
  bool ramp_dead_zone_feedforward = false;
  // A command inside the model's dead zone (0 < |u| < c1) moves nothing in the observer (002
  // eq. 2), but on a rig whose dead zone is narrower it turns the motor unseen, and the valve
  // runs past the set point. Send 0 V there instead.
  bool zero_inside_dead_zone = false;
  double ramp_boundary_layer_deg = 0.0;
  // Add c0·sign(u) so that f_d(u') = u wherever |u| ≥ c1 − c0 (exact inverse of 002 eq. 2).
  bool dead_zone_compensation = false;
  // Observer fed from ControlInput::p_raw_bar instead of the filtered p_bar (no filter lag added
  // to the plant delay, but the pump ripple enters law 2's E-term directly).
  bool observer_uses_raw_pressure = false;
  // Section-aware map (rigs.md balance): with ControlInput::open_nozzles known, x̂_d and the
  // x(t−h) recovered from the measurement use p0 = the map's nominal pressure, so a section
  // switch does not move the valve angle the law aims at. pump_flow_lpm = 0: the paper's map.
  SectionBalanceParams sections{};
  // K_m measured online from whole moves (valve_gain_estimator.hpp): the observer integrates and
  // the law inverts the rig's gain, not the identified one. Off = 002's fixed K_m.
  ValveGainEstimatorParams gain{};
};

// Design conditions of 002 that the paper's own Table 1 numbers do not all meet (rigs.md):
// they are reported, not enforced.
struct SlidingModeDesignCheck {
  double switching_amplitude_v = 0.0;  // u_d/K_m: size of the discontinuous term of u
  bool overcomes_dead_zone = false;    // §4: u_d/K_m > c1
  bool theorem2_gain = false;          // Theorem 2: u_d > K_m c0
  double m1 = 0.0;                     // eq. 17: u_d = m1 + K_m c1
  bool m1_positive = false;            // eq. 18: m1 > 0 (law 2)
  std::optional<std::string> theorem1; // observer gain vs π/(2 h_max), see stability.hpp
  // One human-readable line per unmet condition (empty when all hold).
  std::vector<std::string> warnings() const;
};
// Throws std::invalid_argument if K_m ≤ 0.
SlidingModeDesignCheck check_sliding_mode_design(const SlidingModeParams& p);

class SlidingModeLaw : public PressureController {
 public:
  ControlOutput step(const ControlInput& in) override;
  // Bumpless: the next step() initialises x̂ and its whole history from the measured pressure,
  // so s starts from the true (delayed) state instead of a stale estimate. u0 is not needed: the
  // observer is fed ControlInput::u_applied_prev from then on.
  void reset(double u0) override;
  OutputKind output_kind() const override { return OutputKind::MotorVoltage; }

  const DelayedStateObserver& observer() const noexcept { return observer_; }
  const ValveMap& map() const noexcept { return map_; }
  const SectionBalance& balance() const noexcept { return balance_; }
  const ValveGainEstimator& gain_estimator() const noexcept { return gain_; }
  const SlidingModeParams& params() const noexcept { return p_; }

 protected:
  enum class Variant { kLaw1, kLaw2 };
  // Throws std::invalid_argument naming the offending parameter.
  SlidingModeLaw(Variant variant, const SlidingModeParams& p);

 private:
  Variant variant_;
  SlidingModeParams p_;
  ValveMap map_;
  SectionBalance balance_;
  DelayedStateObserver observer_;
  ValveGainEstimator gain_;
  bool init_pending_ = true;
  bool resting_ = false;
  bool cautious_move_ = false;  // a set-point step under way (ValveGainEstimator's caution)
  int drive_sign_ = 0;          // sign of s while driving toward the surface (0: not yet)
  double correction_filt_ = 0.0;
  bool correction_init_ = false;
  double x_d_prev_ = 0.0, x_d_rate_ = 0.0;
  bool x_d_init_ = false;
};

// 002 eq. 4.
class SlidingModeLaw1 final : public SlidingModeLaw {
 public:
  explicit SlidingModeLaw1(const SlidingModeParams& p) : SlidingModeLaw(Variant::kLaw1, p) {}
  std::string_view name() const override { return "smc1"; }
};

// 002 eq. 16/19. The paper runs it with ĥ = 0 (set observer.h_hat_s = 0).
class SlidingModeLaw2 final : public SlidingModeLaw {
 public:
  explicit SlidingModeLaw2(const SlidingModeParams& p) : SlidingModeLaw(Variant::kLaw2, p) {}
  std::string_view name() const override { return "smc2"; }
};

}  // namespace spray::control
