#include "spray/sim/rig_a_plant.hpp"

#include <algorithm>
#include <cmath>

#include "spray/sim/rig_a_hydraulics.hpp"

namespace spray::sim {
namespace {

const RigAParams& validated(const RigAParams& p) {
  validate(p);
  return p;
}

// 002 eq. (2)
double dead_zone(double u, double c0, double c1) noexcept {
  if (std::abs(u) < c1) return 0.0;
  return u > 0.0 ? u - c0 : u + c0;
}

}  // namespace

RigAPlant::RigAPlant(const RigAParams& params, std::uint64_t seed)
    : params_(validated(params)),
      noise_(params_.noise, seed),
      x_history_(std::max({params_.delay_up_s, params_.delay_down_s, params_.history_min_dt_s}),
                 params_.history_min_dt_s, 0.0, params_.initial_angle_deg),
      h_s_(params_.delay_up_s),
      valves_(params_.boom) {
  reset_to_angle(params_.initial_angle_deg);
}

void RigAPlant::reset_to_angle(double x_deg) noexcept {
  x_deg_ = std::clamp(x_deg, params_.angle_min_deg, params_.angle_max_deg);
  x_history_.reset(t_s_, x_deg_);
  update_outputs(0.0);  // at rest: no hose transient
}

void RigAPlant::reset_to_pressure(double p_bar) noexcept {
  const double p = std::clamp(p_bar, 0.0, params_.p_max_bar);
  double x = rig_a_angle_for_pressure_deg(params_, p);
  if (!std::isfinite(x)) x = params_.angle_max_deg;
  reset_to_angle(x);
}

void RigAPlant::set_sections(SectionMask open) noexcept { valves_.command(open); }

int RigAPlant::section_count() const noexcept {
  return static_cast<int>(params_.boom.nozzles_per_section.size());
}

double RigAPlant::nozzle_flow_lpm() const noexcept {
  return spray::sim::nozzle_flow_lpm(params_.boom, p_true_bar_);
}

double RigAPlant::flow_lpm() const noexcept { return valves_.effective_nozzles() * nozzle_flow_lpm(); }

StepStatus RigAPlant::step(double u_v, double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return StepStatus::InvalidInput;
  StepStatus status = StepStatus::Ok;
  if (!std::isfinite(u_v)) {
    u_v = 0.0;  // a lost command stops the motor
    status = StepStatus::InvalidInput;
  }
  const double u = std::clamp(u_v, -params_.u_max_v, params_.u_max_v);
  const double fd = dead_zone(u, params_.c0_v, params_.c1_v);
  // The delay follows the direction the motor turns; it keeps its last value while stopped.
  if (fd > 0.0) {
    direction_ = 1;
    h_s_ = params_.delay_up_s;
  } else if (fd < 0.0) {
    direction_ = -1;
    h_s_ = params_.delay_down_s;
  }
  x_deg_ = std::clamp(x_deg_ + params_.k_m_deg_per_v_s * fd * dt_s, params_.angle_min_deg,
                      params_.angle_max_deg);  // 002 eq. (1), explicit Euler (ẋ is piecewise constant)
  valves_.step(dt_s);
  t_s_ += dt_s;
  x_history_.push(t_s_, x_deg_);
  update_outputs(dt_s);
  return status;
}

void RigAPlant::update_outputs(double dt_s) noexcept {
  x_delayed_deg_ = x_history_.value_at(t_s_ - h_s_);  // 002 eq. (1): output sees x(t − h)
  const double p_static = rig_a_section_pressure_bar(params_, x_delayed_deg_, valves_.effective_nozzles());
  if (params_.hose_tau_s > 0.0 && dt_s > 0.0) {
    const double a = 1.0 - std::exp(-dt_s / params_.hose_tau_s);  // exact first-order step
    p_true_bar_ += a * (p_static - p_true_bar_);
  } else {
    p_true_bar_ = p_static;
  }
  p_meas_bar_ = p_true_bar_ + noise_.sample(t_s_);
}

}  // namespace spray::sim
