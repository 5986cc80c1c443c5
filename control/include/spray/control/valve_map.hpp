#pragma once
// Rig A valve angle ↔ boom pressure map (002 eq. 1, Table 1) and its inverse (002 §4).
// Pure arithmetic, noexcept at run time; parameters are validated at construction.
namespace spray::control {

struct ValveMapParams {
  double alpha_sqrtpa_per_deg = 1.59e3;  // α, 002 Table 1
  double beta_sqrtpa = -1.04e5;          // β
  double gamma_deg = -53.9;              // γ
  double x_max_deg = 90.0;               // mechanical end of a quarter-turn ball valve (assumption)
};

class ValveMap {
 public:
  // Throws std::invalid_argument (naming the parameter) if the map is not monotonic increasing
  // on [x_zero_deg, x_max_deg] or has no zero-pressure angle below x_max_deg.
  explicit ValveMap(const ValveMapParams& p = {});

  // 002 eq. 1: √y = (α·x + β)/(x + γ), y in Pa. Angles at or below the zero-pressure angle give
  // 0 bar (the valve is wide open to the return); angles past x_max are held at x_max.
  // NaN in → NaN out.
  double pressure_bar(double x_deg) const noexcept;

  // 002 §4: x̂_d = (β − γ√p)/(√p − α), p in Pa. p ≤ 0 → x_zero_deg; pressures past the one at
  // x_max → x_max_deg (the map's asymptote α² is never reached). NaN in → NaN out.
  double angle_deg(double p_bar) const noexcept;

  double x_zero_deg() const noexcept { return x_zero_deg_; }  // −β/α: 0 bar (≈ 65.4°)
  double x_max_deg() const noexcept { return p_.x_max_deg; }
  double p_max_bar() const noexcept { return p_max_bar_; }    // pressure at x_max
  const ValveMapParams& params() const noexcept { return p_; }

 private:
  ValveMapParams p_;
  double x_zero_deg_;
  double p_max_bar_;
};

// Sections and the hydraulic balance (rigs.md): a constant-flow pump Q_p feeds the return valve
// and n open nozzles, Q_p = C_v(x)·√p + n·K_n·√p, K_n = q_ref/√p_ref. The paper's map gives
// p0(x) at n0 nozzles, so C_v(x) = Q_p/√p0(x) − n0·K_n and, for n nozzles,
// √p = Q_p/(Q_p/√p0 + (n − n0)·K_n). These convert between p with n nozzles and the nominal p0
// the map is written for, so the map and its inverse hold whatever sections are open.
struct SectionBalanceParams {
  double pump_flow_lpm = 0.0;           // Q_p; 0 = balance off (the nominal map for every n)
  int nominal_nozzles = 12;             // n0 at which the map holds
  double k_n_lpm_per_sqrtpa = 1.2 / 547.722557505166;  // K_n = q_ref/√p_ref: ISO 03, 1.2 L/min at 3 bar
};

class SectionBalance {
 public:
  // Throws std::invalid_argument naming the parameter (Q_p < 0, n0 < 1 with Q_p > 0, K_n ≤ 0).
  explicit SectionBalance(const SectionBalanceParams& p = {});
  bool enabled() const noexcept { return p_.pump_flow_lpm > 0.0; }

  // p0 such that the map's angle for p0 gives p_bar with n open nozzles:
  // √p0 = Q_p/(Q_p/√p + (n0 − n)·K_n). n < 0 (unknown) or balance off: p_bar. p ≤ 0 → 0;
  // a p the pump cannot reach with n nozzles (denominator ≤ 0) → +inf. NaN in → NaN out.
  double nominal_pressure_bar(double p_bar, double open_nozzles) const noexcept;
  // Inverse: the pressure with n nozzles at the angle where the map gives p0; +inf when nothing
  // takes the pump flow (the check valve opens). n < 0 or balance off: p0_bar.
  double pressure_bar(double p0_bar, double open_nozzles) const noexcept;
  const SectionBalanceParams& params() const noexcept { return p_; }

 private:
  SectionBalanceParams p_;
};

}  // namespace spray::control
