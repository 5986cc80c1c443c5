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

}  // namespace spray::control
