#include "spray/sim/rig_b_plant.hpp"

#include <algorithm>
#include <cmath>

namespace spray::sim {
namespace {

double longest_delay_s(const RigBValveMap& m) {
  double d = 0.0;
  for (const auto& r : m.opening_rows()) d = std::max(d, r.delay_s);
  for (const auto& r : m.closing_rows()) d = std::max(d, r.delay_s);
  return d;
}

}  // namespace

RigBPlant::RigBPlant(const RigBParams& params, std::uint64_t seed)
    : params_(params),
      map_(params_),  // validates
      noise_(params_.noise, seed),
      target_history_(std::max(longest_delay_s(map_), params_.history_min_dt_s),
                      params_.history_min_dt_s, 0.0, 0.0),
      valves_(params_.boom) {
  reset_to_aperture(params_.initial_aperture_pct, params_.initial_motion_opening);
}

void RigBPlant::reset_to_aperture(double aperture_pct, bool opening) noexcept {
  const double a = std::round(aperture_pct / params_.step_pct) * params_.step_pct;
  aperture_pct_ = std::clamp(a, params_.aperture_min_pct, params_.aperture_max_pct);
  opening_ = opening;
  held_direction_ = 0;
  held_s_ = 0.0;
  p_static_bar_ = opening ? map_.opening_bar(aperture_pct_) : map_.closing_bar(aperture_pct_);
  target_history_.reset(t_s_, p_static_bar_);
  p_true_bar_ = p_static_bar_;
  p_meas_bar_ = p_true_bar_ + noise_.sample(t_s_);
}

void RigBPlant::reset_to_pressure(double p_bar, bool opening) noexcept {
  // The reachable aperture (1 % steps) whose branch pressure is nearest; the branch is monotonic
  // but a scan over ≤ 101 steps is simpler and this is not a per-cycle call.
  double best_a = aperture_pct_, best_err = -1.0;
  for (double a = params_.aperture_min_pct; a <= params_.aperture_max_pct + 1e-9; a += params_.step_pct) {
    const double p = opening ? map_.opening_bar(a) : map_.closing_bar(a);
    const double err = std::abs(p - p_bar);
    if (best_err < 0.0 || err < best_err) {
      best_err = err;
      best_a = a;
    }
  }
  reset_to_aperture(best_a, opening);
}

// The valve map (Table 2) is taken as independent of the section count: the sections change
// only the applied volume here.
void RigBPlant::set_sections(SectionMask open) noexcept { valves_.command(open); }

int RigBPlant::section_count() const noexcept {
  return static_cast<int>(params_.boom.nozzles_per_section.size());
}

double RigBPlant::nozzle_flow_lpm() const noexcept {
  return spray::sim::nozzle_flow_lpm(params_.boom, p_true_bar_);
}

double RigBPlant::flow_lpm() const noexcept { return valves_.effective_nozzles() * nozzle_flow_lpm(); }

StepStatus RigBPlant::step(double u_v, double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return StepStatus::InvalidInput;
  StepStatus status = StepStatus::Ok;
  if (!std::isfinite(u_v)) {
    u_v = 0.0;  // a lost command releases the valve
    status = StepStatus::InvalidInput;
  }
  const double u = std::clamp(u_v, -params_.u_max_v, params_.u_max_v);
  const int dir = std::abs(u) >= params_.hold_threshold_v ? (u > 0.0 ? 1 : -1) : 0;

  // Time-proportioning actuator (000 'Slew rate', 'Output resolution'): every pulse_s of held
  // voltage moves one step_pct; a release or reversal forfeits the unfinished pulse.
  if (dir != held_direction_) {
    held_direction_ = dir;
    held_s_ = 0.0;
  }
  if (dir != 0) {
    held_s_ += dt_s;
    while (held_s_ >= params_.pulse_s - 1e-9) {
      held_s_ -= params_.pulse_s;
      const double a = std::clamp(aperture_pct_ + dir * params_.step_pct, params_.aperture_min_pct,
                                  params_.aperture_max_pct);  // saturation, 000
      if (a != aperture_pct_) {
        aperture_pct_ = a;
        opening_ = dir > 0;
        p_static_bar_ = map_.hysteresis_bar(p_static_bar_, aperture_pct_, opening_);
      }
    }
  }

  valves_.step(dt_s);
  t_s_ += dt_s;
  target_history_.push(t_s_, p_static_bar_);
  // FOPDT at the present operating point (000 Table 2): dead time on the static target, then τ.
  const double t_r = map_.delay_s(aperture_pct_, opening_);
  const double tau = params_.tau_scale * map_.tau_s(aperture_pct_, opening_);
  const double target = target_history_.value_at(t_s_ - t_r);
  p_true_bar_ += (1.0 - std::exp(-dt_s / tau)) * (target - p_true_bar_);  // exact first-order step
  p_meas_bar_ = p_true_bar_ + noise_.sample(t_s_);
  return status;
}

}  // namespace spray::sim
