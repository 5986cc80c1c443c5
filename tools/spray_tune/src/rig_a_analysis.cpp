#include "spray/tune/rig_a_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "spray/control/stability.hpp"
#include "spray/control/ziegler_nichols.hpp"
#include "spray/tune/signal_analysis.hpp"

namespace spray::tune {
namespace {

const char* dir_name(int d) { return d > 0 ? "up" : "down"; }

// |command| at time t, linear between samples.
double command_at(const Record& r, double t) {
  const std::size_t i = r.index_at(t);
  if (i == 0) return std::fabs(r.command.front());
  if (i >= r.size()) return std::fabs(r.command.back());
  const double f = (t - r.t_s[i - 1]) / (r.t_s[i] - r.t_s[i - 1]);
  return std::fabs(r.command[i - 1] + f * (r.command[i] - r.command[i - 1]));
}

double mean_between(const Record& r, std::span<const double> y, double t0, double t1) {
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = r.index_at(t0); i < r.size() && r.t_s[i] < t1; ++i) {
    s += y[i];
    ++n;
  }
  return n > 0 ? s / static_cast<double>(n) : std::nan("");
}

void require_record(const Segment& s, const char* what) {
  if (s.rec.size() < 20) throw std::invalid_argument(std::string(what) + ": record too short");
  if (s.direction != 1 && s.direction != -1) throw std::invalid_argument(std::string(what) + ": direction must be +1 or -1");
}

double round_to(double v, double q) { return std::round(v / q) * q; }

}  // namespace

std::vector<double> recovered_angle_deg(const Record& rec, const RigAAnalysisParams& p) {
  const control::ValveMap map(p.map);
  const control::SectionBalance balance(p.sections);
  std::vector<double> x = zero_phase_filter(rec.p_raw_bar, p.filters);
  for (double& v : x) v = map.angle_deg(balance.nominal_pressure_bar(v, p.open_nozzles));
  return x;
}

BreakawayResult analyze_breakaway(const Segment& ramp, double delay_s, const RigAAnalysisParams& p) {
  require_record(ramp, "dead-zone ramp");
  const std::vector<double> x = recovered_angle_deg(ramp.rec, p);
  OnsetParams op;
  op.rest_s = p.rest_s;
  op.sigma_factor = p.sigma_factor;
  op.min_threshold = p.min_threshold_deg;
  op.fit_hi_fraction = 0.7;  // the departure before the stop, not the corner where it ends
  op.baseline_before_departure = true;
  const auto onset = find_onset(ramp.rec.t_s, x, ramp.t_cmd_s, ramp.direction, op);
  if (!onset) {
    // The ramp's peak: at t_end_s the command is already back at 0 V.
    double peak = 0.0;
    for (double c : ramp.rec.command) peak = std::max(peak, std::fabs(c));
    throw std::invalid_argument(fmt::format("dead-zone ramp ({}): the pressure never left its rest level "
                                            "(ramp up to {:.2f} V)",
                                            dir_name(ramp.direction), peak));
  }
  BreakawayResult r;
  r.direction = ramp.direction;
  r.ramp_v_per_s = ramp.amplitude;
  r.t_onset_s = onset->t_onset_s;
  r.delay_used_s = std::max(0.0, delay_s);
  r.threshold_deg = onset->threshold;
  // The pressure shows x(t − h): the valve started h before the pressure did.
  const double t_motion = std::max(ramp.t_cmd_s, onset->t_onset_s - r.delay_used_s);
  r.u_breakaway_v = command_at(ramp.rec, t_motion);
  r.u_at_detect_v = command_at(ramp.rec, onset->t_detect_s);
  return r;
}

PulseResult analyze_pulse(const Segment& pulse, const RigAAnalysisParams& p) {
  require_record(pulse, "pulse");
  const Record& rec = pulse.rec;
  const std::vector<double> x = recovered_angle_deg(rec, p);
  OnsetParams op;
  op.rest_s = p.rest_s;
  op.sigma_factor = p.sigma_factor;
  op.min_threshold = p.min_threshold_deg;
  op.fit_lo_fraction = 0.2;  // the middle of the angle's ramp: away from both rounded corners
  op.fit_hi_fraction = 0.8;
  const auto onset = find_onset(rec.t_s, x, pulse.t_cmd_s, pulse.direction, op);
  if (!onset)
    throw std::invalid_argument(fmt::format("pulse {} at {:.2f} V: no pressure response", dir_name(pulse.direction),
                                            pulse.amplitude));
  PulseResult r;
  r.direction = pulse.direction;
  r.u_v = pulse.amplitude;
  r.duration_s = pulse.t_end_s - pulse.t_cmd_s;
  if (!(r.duration_s > 0.0)) throw std::invalid_argument("pulse: no duration");
  r.delay_s = onset->t_onset_s - pulse.t_cmd_s;
  r.velocity_fit_deg_per_s = std::fabs(onset->slope_per_s);
  // The speed from the displacement between the two rests: an integrator keeps exactly
  // K_m·f_d(u)·T of a pulse of length T (002 eq. 1), whatever the delay, and both rest levels
  // are averages over many samples, where the ramp's slope rests on a short, filtered stretch.
  const double after0 = rec.t_s.back() - p.rest_s;
  if (after0 < pulse.t_end_s + r.delay_s + 0.05)
    throw std::invalid_argument(fmt::format("pulse {} at {:.2f} V: record ends before the pressure settled",
                                            dir_name(pulse.direction), pulse.amplitude));
  const double x_after = mean_between(rec, x, after0, rec.t_s.back() + 1.0);
  r.velocity_deg_per_s = std::fabs(x_after - onset->baseline) / r.duration_s;

  const std::vector<double> pf = zero_phase_filter(rec.p_raw_bar, p.filters);
  r.p_start_bar = mean_between(rec, pf, pulse.t_cmd_s - p.rest_s, pulse.t_cmd_s);
  r.p_end_bar = mean_between(rec, pf, after0, rec.t_s.back() + 1.0);
  r.dp_dt_bar_per_s = std::fabs(r.p_end_bar - r.p_start_bar) / r.duration_s;
  // For the record: a bare threshold (0.05 bar) on the causal filter the daemon runs.
  OnsetParams cp;
  cp.rest_s = p.rest_s;
  cp.min_threshold = 0.05;
  if (const auto co = find_onset(rec.t_s, rec.p_filt_bar, pulse.t_cmd_s, pulse.direction, cp))
    r.detect_lag_s = co->t_detect_s - onset->t_onset_s;
  return r;
}

ValveGainFit fit_valve_gain(std::span<const PulseResult> pulses, int direction) {
  std::vector<double> u, v;
  for (const auto& q : pulses)
    if (q.direction == direction) {
      u.push_back(q.u_v);
      v.push_back(q.velocity_deg_per_s);
    }
  const auto [lo, hi] = std::minmax_element(u.begin(), u.end());
  if (u.size() < 2 || *hi - *lo < 0.5)
    throw std::invalid_argument(fmt::format("valve gain ({}): needs pulses at two or more voltages at least 0.5 V apart",
                                            dir_name(direction)));
  const auto fit = fit_line(u, v, 0, u.size());  // "t" is the voltage here
  if (!fit || !(fit->slope > 0.0))
    throw std::invalid_argument(fmt::format("valve gain ({}): the valve speed does not grow with the voltage",
                                            dir_name(direction)));
  ValveGainFit g;
  g.direction = direction;
  g.k_m_deg_per_vs = fit->slope;
  g.c0_v = -fit->intercept / fit->slope;
  g.points = fit->n;
  g.rms_deg_per_s = fit->rms;
  return g;
}

double map_slope_bar_per_deg(const control::ValveMap& map, double p_bar) {
  const double x = map.angle_deg(p_bar);
  constexpr double h = 0.01;
  return (map.pressure_bar(x + h) - map.pressure_bar(x - h)) / (2.0 * h);
}

IntegratingReactionCurve analyze_step_integrating(const Segment& step, double c0_v, const RigAAnalysisParams& p) {
  require_record(step, "reaction-curve step");
  const Record& rec = step.rec;
  const std::vector<double> pf = zero_phase_filter(rec.p_raw_bar, p.filters);
  const RestStats rest = rest_stats(rec.t_s, pf, step.t_cmd_s - p.rest_s, step.t_cmd_s);
  // On an integrating plant the steepest part of the reaction curve is the whole ramp: its
  // tangent is a least-squares line over the ramp's middle (20–80 % of the change), where a
  // short secant would pick the noise's steepest moment.
  OnsetParams op;
  op.rest_s = p.rest_s;
  op.sigma_factor = p.sigma_factor;
  op.fit_lo_fraction = 0.2;
  op.fit_hi_fraction = 0.8;
  const auto tan = find_onset(rec.t_s, pf, step.t_cmd_s, step.direction, op);
  if (!tan)
    throw std::invalid_argument(fmt::format("reaction-curve step {}: no pressure ramp", dir_name(step.direction)));
  IntegratingReactionCurve r;
  r.direction = step.direction;
  r.u_v = step.amplitude;
  r.c0_v = c0_v;
  r.slope_bar_per_s = std::fabs(tan->slope_per_s);
  r.p_start_bar = rest.mean;
  r.apparent_delay_s = tan->t_onset_s - step.t_cmd_s;  // where the tangent leaves the initial value (000 Fig. 4)
  const double drive = step.amplitude - c0_v;
  if (!(drive > 0.0))
    throw std::invalid_argument(fmt::format("reaction-curve step {}: {:.2f} V is inside the dead zone (c0 = {:.2f} V)",
                                            dir_name(step.direction), step.amplitude, c0_v));
  r.r_bar_per_vs = r.slope_bar_per_s / drive;
  if (!(r.apparent_delay_s > 0.0))
    throw std::invalid_argument(fmt::format("reaction-curve step {}: no dead time found", dir_name(step.direction)));
  const control::FopdtModel equivalent{r.r_bar_per_vs * 1.0, 1.0, r.apparent_delay_s};  // k/τ = R
  r.pi = control::ziegler_nichols_open_loop(equivalent, control::ControllerType::PI);
  r.pid = control::ziegler_nichols_open_loop(equivalent, control::ControllerType::PID);
  return r;
}

Smc2Design design_smc2(const RigAIdentification& id, const Smc2DesignParams& dp, const control::SlidingModeParams& base) {
  if (!(id.k_m_deg_per_vs.value > 0.0)) throw std::invalid_argument("design_smc2: K_m must be > 0");
  if (!(id.h_up_s.value > 0.0) || !(id.h_down_s.value > 0.0)) throw std::invalid_argument("design_smc2: delays must be > 0");
  if (!(dp.e_fraction > 0.0 && dp.e_fraction < 1.0)) throw std::invalid_argument("design_smc2: e_fraction must be in (0, 1)");
  if (!(dp.h_max_margin >= 0.0)) throw std::invalid_argument("design_smc2: h_max_margin must be >= 0");
  if (!(dp.ud_margin_v > 0.0)) throw std::invalid_argument("design_smc2: ud_margin_v must be > 0");
  Smc2Design d;
  // Rounded to what is worth writing: mV, ms, three digits of K_m.
  d.k_m = round_to(id.k_m_deg_per_vs.value, 0.001);
  d.c0 = round_to(id.c0_v.value, 0.01);
  d.c1 = round_to(id.c1_v.value, 0.01);
  if (d.c0 > d.c1) {
    d.notes.push_back(fmt::format("measured c0 = {:.2f} V > c1 = {:.2f} V (002 eq. 2 needs c0 <= c1): c0 set to c1",
                                  d.c0, d.c1));
    d.c0 = d.c1;
  }
  if (d.c0 < 0.0) {
    d.notes.push_back(fmt::format("measured c0 = {:.2f} V < 0: set to 0", d.c0));
    d.c0 = 0.0;
  }
  d.h_up = round_to(id.h_up_s.value, 0.001);
  d.h_down = round_to(id.h_down_s.value, 0.001);
  d.h_max = std::ceil((1.0 + dp.h_max_margin) * std::max(d.h_up, d.h_down) * 1000.0 - 1e-6) / 1000.0;
  if (base.observer.h_hat_s > d.h_max) d.h_max = base.observer.h_hat_s;  // the config's fixed ĥ must fit too
  d.e_bound = control::max_stable_observer_gain(d.h_max);  // 002 Theorem 1
  d.e = std::floor(dp.e_fraction * d.e_bound * 100.0) / 100.0;
  // 002 §4: u_d/K_m > c1, so the switching term alone drives the motor past its dead zone;
  // eq. 17-18: m1 = u_d − K_m c1 > 0.
  d.u_d = std::ceil(d.k_m * (d.c1 + dp.ud_margin_v) * 100.0) / 100.0;
  if (d.u_d / d.k_m >= base.u_max_v)
    d.notes.push_back(fmt::format("u_d/K_m = {:.2f} V reaches u_max = {:.1f} V: no authority left for a·s", d.u_d / d.k_m,
                                  base.u_max_v));
  d.m1 = d.u_d - d.k_m * d.c1;

  d.params = base;
  auto& o = d.params.observer;
  o.k_m_deg_per_vs = d.k_m;
  o.c0_v = d.c0;
  o.c1_v = d.c1;
  o.e_per_s = d.e;
  o.follow_direction = true;
  o.h_hat_open_s = d.h_up;
  o.h_hat_close_s = d.h_down;
  o.h_max_s = d.h_max;
  d.params.u_d_v = d.u_d;
  d.params.dead_zone_compensation = false;  // u_d already overcomes it (002 §4)
  d.check = control::check_sliding_mode_design(d.params);
  return d;
}

}  // namespace spray::tune
