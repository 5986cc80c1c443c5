#include "spray/tune/experiments.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "spray/tune/signal_analysis.hpp"

namespace spray::tune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* dir_name(int d) { return d > 0 ? "up" : "down"; }

// Brings Rig A's pressure near `target` with pulses at u_move, each as long as the last pulse's
// measured rate says; the integrating valve keeps whatever displacement a pulse gave.
class Positioner {
 public:
  Positioner(RigSession& s, double u_move, std::vector<std::string>& log) : s_(s), u_(u_move), log_(log) {}

  double go(double target, double tol) {
    double p = s_.hold(0.6, 0.0);
    for (int it = 0; it < 12; ++it) {
      const double e = target - p;
      if (std::fabs(e) <= tol) return p;
      const int dir = e > 0.0 ? 1 : -1;
      double& rate = rate_[dir > 0 ? 1 : 0];
      const double t = std::clamp(std::fabs(e) / rate, 0.02, 2.0);
      s_.hold(t, dir * u_);
      const double p_new = s_.hold(0.6, 0.0);
      const double moved = dir * (p_new - p);
      if (moved > 0.03) {
        rate = moved / t;
      } else if (t >= 2.0) {
        throw ExperimentFailed(fmt::format("positioning: a 2 s pulse at {:+.1f} V moved the pressure by {:.3f} bar: "
                                           "the valve does not respond (dead zone above {:.1f} V?)",
                                           dir * u_, moved, u_));
      } else {
        rate *= 0.5;
      }
      p = p_new;
    }
    log_.push_back(fmt::format("positioning: {:.2f} bar reached instead of {:.2f} bar", p, target));
    return p;
  }
  double rate(int dir) const { return rate_[dir > 0 ? 1 : 0]; }
  double u_move() const { return u_; }

 private:
  RigSession& s_;
  double u_;
  std::vector<std::string>& log_;
  double rate_[2] = {3.0, 3.0};  // bar/s at u_move, down and up; first guess
};

// (a) A slow ramp from 0 V in `dir`, until the causal-filtered pressure has left its rest level
// (and ep.ramp_extra_s more, so the departure can be fitted), then stop.
Segment ramp_experiment(RigSession& s, int dir, const RigAExperimentParams& ep) {
  Segment seg;
  seg.kind = "ramp";
  seg.direction = dir;
  seg.amplitude = ep.ramp_v_per_s;
  s.hold(ep.rest_s, 0.0, &seg.rec);
  const RestStats rest = rest_stats(seg.rec.t_s, seg.rec.p_filt_bar, s.now_s() - 0.5, s.now_s() + 1.0);
  const double threshold = std::max(ep.live_threshold_bar, 8.0 * rest.sigma);
  const CycleSample& first = s.cycle(0.0, &seg.rec);
  seg.t_cmd_s = first.t_s;
  double t_detect = kNaN;
  for (;;) {
    const double u = dir * ep.ramp_v_per_s * (s.now_s() + s.dt_s() - seg.t_cmd_s);
    if (std::fabs(u) > s.u_max_v())
      throw ExperimentFailed(fmt::format("dead-zone ramp {}: no pressure change up to {:.1f} V", dir_name(dir), s.u_max_v()));
    const CycleSample& c = s.cycle(u, &seg.rec);
    if (std::isnan(t_detect) && dir * (c.p_filt_bar - rest.mean) > threshold) t_detect = c.t_s;
    if (!std::isnan(t_detect) && c.t_s >= t_detect + ep.ramp_extra_s) break;
  }
  seg.t_end_s = s.cycle(0.0, &seg.rec).t_s;
  s.hold(ep.after_s, 0.0, &seg.rec);
  return seg;
}

// A constant voltage held for `duration_s`, or (stop_dp_bar > 0) until the causal-filtered
// pressure moved by stop_dp_bar (at most duration_s), from rest and back to rest.
Segment pulse_experiment(RigSession& s, const char* kind, int dir, double u, double duration_s, double stop_dp_bar,
                         const RigAExperimentParams& ep) {
  Segment seg;
  seg.kind = kind;
  seg.direction = dir;
  seg.amplitude = u;
  const double p0 = s.hold(ep.rest_s, 0.0, &seg.rec);
  const auto n = std::max(1L, static_cast<long>(std::llround(duration_s / s.dt_s())));
  for (long i = 0; i < n; ++i) {
    const CycleSample& c = s.cycle(dir * u, &seg.rec);
    if (i == 0) seg.t_cmd_s = c.t_s;
    if (stop_dp_bar > 0.0 && dir * (c.p_filt_bar - p0) >= stop_dp_bar) break;
  }
  seg.t_end_s = s.cycle(0.0, &seg.rec).t_s;
  s.hold(ep.after_s, 0.0, &seg.rec);
  return seg;
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? kNaN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

template <class F>
auto analysis(const char* what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw ExperimentFailed(fmt::format("{}: {}", what, e.what()));
  }
}

// One section switch from rest: the command at the first cycle, then cycles until the feedback
// reports the new end (+ ep.section_after_s). Returns the sample, command → end position.
double section_switch(RigSession& s, int section, bool opening, const RigAExperimentParams& ep, double period_s,
                      Segment& seg) {
  const uint32_t bit = 1u << section;
  seg.kind = opening ? "section_open" : "section_close";
  seg.direction = opening ? -1 : 1;  // on the pressure: closing raises it
  seg.amplitude = section;
  s.hold(ep.section_rest_s, 0.0, &seg.rec);
  s.set_sections(opening ? s.configured_sections() : s.configured_sections() & ~bit);
  seg.t_cmd_s = s.cycle(0.0, &seg.rec).t_s;
  for (;;) {
    const CycleSample& c = s.cycle(0.0, &seg.rec);
    if (((c.sections_fb & bit) != 0u) == opening) {
      seg.t_end_s = c.t_s;
      break;
    }
    if (c.t_s - seg.t_cmd_s > ep.section_timeout_s)
      throw ExperimentFailed(fmt::format("section valves: section {} did not report {} within {:.1f} s of the command",
                                         section + 1, opening ? "open" : "closed", ep.section_timeout_s));
  }
  s.hold(ep.section_after_s, 0.0, &seg.rec);
  return std::max(0.0, seg.t_end_s - seg.t_cmd_s - 0.5 * period_s);
}

}  // namespace

SectionTimingResults run_section_timing(RigSession& s, const daemon::RigConfig& cfg, const RigAExperimentParams& ep) {
  SectionTimingResults r;
  r.feedback_period_s = cfg.loop.section_timing.feedback_period_s;
  const int n = static_cast<int>(cfg.loop.nozzles_per_section.size());
  if (n > 32) throw ExperimentFailed("section valves: more than 32 sections");
  const RigAAnalysisParams ap = rig_a_analysis_params(cfg);
  r.valves.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r.valves[static_cast<std::size_t>(i)].section = i;
  for (int rep = 0; rep < ep.section_switches; ++rep) {
    for (int i = 0; i < n; ++i) {
      auto& v = r.valves[static_cast<std::size_t>(i)];
      for (const bool opening : {false, true}) {
        Segment seg;
        const double sample = section_switch(s, i, opening, ep, r.feedback_period_s, seg);
        (opening ? v.open_samples_s : v.close_samples_s).push_back(sample);
        // The pressure's onset: zero-phase [filters], the ramp's start (5–30 % of the jump) fitted
        // back to the rest level.
        const std::vector<double> y = zero_phase_filter(seg.rec.p_raw_bar, ap.filters);
        OnsetParams op;
        op.rest_s = 0.8 * ep.section_rest_s;
        op.min_threshold = 0.02;
        op.fit_lo_fraction = 0.05;
        op.fit_hi_fraction = 0.3;
        op.t_fit_end_s = seg.t_end_s + ep.section_after_s * 0.5;
        try {
          if (const auto o = find_onset(seg.rec.t_s, y, seg.t_cmd_s, seg.direction, op))
            (opening ? v.open_onset_s : v.close_onset_s).push_back(o->t_onset_s - seg.t_cmd_s);
        } catch (const std::invalid_argument&) {
          // no baseline or no jump (instant valves at a low pressure): the dead time stays unknown
        }
        r.switches.push_back(std::move(seg));
      }
    }
  }
  std::vector<double> on_close, on_open;
  double fastest = 1e300;
  for (auto& v : r.valves) {
    v.close_s = mean_of(v.close_samples_s);
    v.open_s = mean_of(v.open_samples_s);
    fastest = std::min({fastest, v.close_s, v.open_s});
    if (!v.close_onset_s.empty()) v.close_dead_s = std::clamp(median(v.close_onset_s), 0.0, v.close_s);
    if (!v.open_onset_s.empty()) v.open_dead_s = std::clamp(median(v.open_onset_s), 0.0, v.open_s);
    on_close.insert(on_close.end(), v.close_onset_s.begin(), v.close_onset_s.end());
    on_open.insert(on_open.end(), v.open_onset_s.begin(), v.open_onset_s.end());
  }
  r.dead_close_s = median(on_close);
  r.dead_open_s = median(on_open);
  if (std::isfinite(r.dead_close_s) && std::isfinite(r.dead_open_s))
    r.dead_time_s = std::clamp(0.5 * (r.dead_close_s + r.dead_open_s), 0.0, fastest);
  return r;
}

RigAAnalysisParams rig_a_analysis_params(const daemon::RigConfig& cfg) {
  RigAAnalysisParams p;
  p.filters = cfg.loop.filters;
  p.map = cfg.controllers.smc2.map;
  p.sections = cfg.controllers.smc2.sections;
  p.open_nozzles = std::accumulate(cfg.loop.nozzles_per_section.begin(), cfg.loop.nozzles_per_section.end(), 0);
  return p;
}

RigAResults run_rig_a(RigSession& s, const daemon::RigConfig& cfg, const std::set<std::string>& which,
                      const RigAExperimentParams& ep, const Smc2DesignParams& dp) {
  RigAResults r;
  const auto& np = cfg.loop.setpoint;
  r.operating_bar = std::isfinite(ep.operating_bar) ? ep.operating_bar : 0.5 * (np.p_min_bar + np.p_max_bar);
  const double u_move = std::isfinite(ep.move_v) ? ep.move_v : 0.5 * s.u_max_v();
  const auto& smc = cfg.controllers.smc2.observer;
  Positioner pos(s, u_move, r.log);
  s.hold(0.5, 0.0);  // first frames (the safety watch allows startup_grace_ms for them)
  r.log.push_back(fmt::format("operating point {:.2f} bar; positioning at {:.1f} V", r.operating_bar, u_move));

  if (which.count("deadzone") != 0u) {
    for (int dir : {1, -1}) {
      pos.go(r.operating_bar, ep.position_tolerance_bar);
      r.ramps.push_back(ramp_experiment(s, dir, ep));
      const Segment& seg = r.ramps.back();
      const double u_stop = std::fabs(seg.rec.command[seg.rec.index_at(seg.t_end_s) - 1]);  // the last ramp cycle
      r.log.push_back(fmt::format("deadzone {}: ramp {:.2f} V/s from 0 V, stopped at {:.2f} V", dir_name(dir),
                                  ep.ramp_v_per_s, u_stop));
    }
  }
  // The dead zone so far (the breakaway without the delay correction, a few 10 mV high), or the config's.
  double c1 = smc.c1_v;
  if (!r.ramps.empty()) {
    std::vector<double> b;
    const RigAAnalysisParams ap = rig_a_analysis_params(cfg);
    for (const auto& seg : r.ramps)
      b.push_back(analysis("dead zone", [&] { return analyze_breakaway(seg, 0.0, ap); }).u_breakaway_v);
    c1 = mean_of(b);
  }
  const double u_pulse = std::clamp(std::max(2.0 * c1, c1 + 3.0), c1 + 1.0, 0.75 * s.u_max_v());

  if (which.count("delay") != 0u) {
    for (int rep = 0; rep < ep.delay_repeats; ++rep) {
      pos.go(r.operating_bar, ep.position_tolerance_bar + 0.25);
      for (int dir : {1, -1}) r.delay_pulses.push_back(pulse_experiment(s, "pulse", dir, u_pulse, ep.delay_pulse_s, 0.0, ep));
    }
    r.log.push_back(fmt::format("delay: {} pulses of {:.0f} ms at ±{:.2f} V", r.delay_pulses.size(),
                                ep.delay_pulse_s * 1e3, u_pulse));
  }

  if (which.count("gain") != 0u) {
    // Pulse lengths that move the pressure about gain_dp_bar: the rate at u_pulse (delay
    // pulses, else the positioner's at u_move) scaled by the drive beyond the dead zone.
    const RigAAnalysisParams ap = rig_a_analysis_params(cfg);
    double rate_ref[2] = {pos.rate(-1), pos.rate(1)};
    double u_ref = u_move;
    if (!r.delay_pulses.empty()) {
      u_ref = u_pulse;
      for (int dir : {-1, 1}) {
        std::vector<double> rates;
        for (const auto& seg : r.delay_pulses)
          if (seg.direction == dir) rates.push_back(analysis("delay", [&] { return analyze_pulse(seg, ap); }).dp_dt_bar_per_s);
        rate_ref[dir > 0 ? 1 : 0] = median(rates);
      }
    }
    for (double above : ep.gain_levels_above_c1_v) {
      const double u = std::min(c1 + above, 0.9 * s.u_max_v());
      pos.go(r.operating_bar, ep.position_tolerance_bar + 0.25);
      for (int dir : {1, -1}) {
        const double rate = rate_ref[dir > 0 ? 1 : 0] * (u - c1) / std::max(u_ref - c1, 0.1);
        const double t = std::clamp(ep.gain_dp_bar / std::max(rate, 1e-3), 0.15, 1.5);
        r.gain_pulses.push_back(pulse_experiment(s, "pulse", dir, u, t, 0.0, ep));
      }
    }
    r.log.push_back(fmt::format("gain: {} pulses at {} levels from {:.2f} V", r.gain_pulses.size(),
                                ep.gain_levels_above_c1_v.size(), c1 + ep.gain_levels_above_c1_v.front()));
  }

  if (which.count("step") != 0u) {
    const double u = std::min(c1 + ep.step_above_c1_v, s.u_max_v());
    for (int dir : {1, -1}) {
      pos.go(r.operating_bar, ep.position_tolerance_bar);
      r.steps.push_back(pulse_experiment(s, "step", dir, u, 3.0, ep.step_dp_bar, ep));
    }
    r.log.push_back(fmt::format("step: ±{:.2f} V held until the pressure moved {:.2f} bar", u, ep.step_dp_bar));
  }
  if (which.count("sections") != 0u) {
    const double p_sec = np.p_min_bar + ep.section_operating_fraction * (np.p_max_bar - np.p_min_bar);
    const double p_at = pos.go(p_sec, ep.position_tolerance_bar + 0.25);
    r.sections = run_section_timing(s, cfg, ep);
    r.sections->operating_bar = p_at;
    r.log.push_back(fmt::format("sections: each of {} sections closed and reopened {} times at {:.2f} bar, valve held",
                                r.sections->valves.size(), ep.section_switches, p_at));
  }
  pos.go(r.operating_bar, ep.position_tolerance_bar + 0.25);  // leave the rig where it was asked to work
  s.release(0.1);
  analyze_rig_a(r, cfg, dp);
  return r;
}

void analyze_rig_a(RigAResults& r, const daemon::RigConfig& cfg, const Smc2DesignParams& dp) {
  const RigAAnalysisParams ap = rig_a_analysis_params(cfg);
  const auto& smc = cfg.controllers.smc2.observer;
  auto& id = r.id;
  r.delay.clear();
  r.breakaway.clear();
  r.gain.clear();
  r.valve_gain.clear();
  r.reaction.clear();

  // (b) delays: the median over the pulses of each direction.
  for (const auto& seg : r.delay_pulses) r.delay.push_back(analysis("delay", [&] { return analyze_pulse(seg, ap); }));
  for (int dir : {1, -1}) {
    std::vector<double> d;
    for (const auto& q : r.delay)
      if (q.direction == dir) d.push_back(q.delay_s);
    Figure& f = dir > 0 ? id.h_up_s : id.h_down_s;
    if (d.empty()) {
      f = {dir > 0 ? smc.h_hat_open_s : smc.h_hat_close_s,
           fmt::format("from the config (controller.smc2.{}): delay experiment not run", dir > 0 ? "h_hat_up_s" : "h_hat_down_s")};
    } else {
      f = {median(d), fmt::format("median of {} pulses from rest: command to the onset of the pressure ramp "
                                  "(zero-phase [filters], line fit back to the rest level)",
                                  d.size())};
    }
  }
  // (a) breakaway per direction, the valve starting one delay before the pressure shows it.
  for (const auto& seg : r.ramps)
    r.breakaway.push_back(analysis("dead zone", [&] {
      return analyze_breakaway(seg, seg.direction > 0 ? id.h_up_s.value : id.h_down_s.value, ap);
    }));
  if (r.breakaway.empty()) {
    id.c1_v = {smc.c1_v, "from the config (controller.smc2.c1_v): dead-zone experiment not run"};
  } else {
    std::vector<double> b;
    std::string parts;
    for (const auto& q : r.breakaway) {
      b.push_back(q.u_breakaway_v);
      parts += fmt::format("{} {:.2f} V, ", dir_name(q.direction), q.u_breakaway_v);
    }
    id.c1_v = {mean_of(b), fmt::format("breakaway of a {:.2f} V/s ramp from 0 V ({}mean)", r.breakaway.front().ramp_v_per_s, parts)};
  }
  // (c) valve speed against voltage: K_m and c0 (002 eq. 1-2); the delay pulses count too.
  for (const auto& seg : r.gain_pulses) r.gain.push_back(analysis("gain", [&] { return analyze_pulse(seg, ap); }));
  if (!r.gain.empty()) {
    r.gain.insert(r.gain.end(), r.delay.begin(), r.delay.end());
    for (int dir : {1, -1}) r.valve_gain.push_back(analysis("valve gain", [&] { return fit_valve_gain(r.gain, dir); }));
  }
  if (r.valve_gain.empty()) {
    id.k_m_deg_per_vs = {smc.k_m_deg_per_vs, "from the config (controller.smc2.k_m_deg_per_vs): gain experiment not run"};
    id.c0_v = {smc.c0_v, "from the config (controller.smc2.c0_v): gain experiment not run"};
  } else {
    const auto& up = r.valve_gain[0];
    const auto& down = r.valve_gain[1];
    id.k_m_deg_per_vs = {0.5 * (up.k_m_deg_per_vs + down.k_m_deg_per_vs),
                         fmt::format("slope of valve speed vs voltage, {} pulses (up {:.3f}, down {:.3f} deg/(V s)); "
                                     "speed of the angle recovered through the config's map",
                                     up.points + down.points, up.k_m_deg_per_vs, down.k_m_deg_per_vs)};
    id.c0_v = {0.5 * (up.c0_v + down.c0_v), fmt::format("zero-speed voltage of that line (up {:.2f}, down {:.2f} V)",
                                                        up.c0_v, down.c0_v)};
  }
  r.map_slope_bar_per_deg = map_slope_bar_per_deg(control::ValveMap(ap.map), r.operating_bar);
  // Reaction curve of the integrating valve: PI/PID (000 Table 1).
  for (const auto& seg : r.steps)
    r.reaction.push_back(analysis("reaction curve", [&] { return analyze_step_integrating(seg, id.c0_v.value, ap); }));
  r.pi_source.reset();
  for (const auto& q : r.reaction)
    if (!r.pi_source || q.pi.kp < r.pi_source->pi.kp) r.pi_source = q;  // the cautious direction
  r.smc2 = analysis("smc2 design", [&] { return design_smc2(id, dp, cfg.controllers.smc2); });
}

RigBAnalysisParams rig_b_analysis_params(const daemon::RigConfig& cfg, control::FopdtMethod method, double detune) {
  RigBAnalysisParams ap;
  ap.filters = cfg.loop.filters;
  ap.fopdt.method = method;
  ap.detune = detune;
  return ap;
}

RigBResults run_rig_b(RigSession& s, const daemon::RigConfig& cfg, const std::set<std::string>& which,
                      const RigBExperimentParams& ep, const RigBAnalysisParams& ap) {
  RigBResults r;
  if (which.count("reaction") == 0u) throw std::invalid_argument("Rig B has one experiment, 'reaction': nothing to run");
  if (ep.from_pct.empty()) throw std::invalid_argument("no operating points");
  const auto& tp = cfg.loop.time_proportioning;
  const double slew = tp.slew_rate_pct_per_s;
  auto travel_s = [&](double from, double to) { return std::fabs(to - from) / slew + tp.min_pulse_s; };
  s.hold(1.0, s.aperture_estimate());
  if (ep.home) {
    // The low-pressure end stop: fully open (+V opens, 000 'Saturation').
    const double t_home = 100.0 / slew + 2.0;
    const auto n = static_cast<long>(std::llround(t_home / s.dt_s()));
    for (long i = 0; i < n; ++i) s.cycle_volts(tp.drive_voltage_v);
    s.reset_aperture_estimate(100.0);
    r.log.push_back(fmt::format("homed: {:.0f} s fully opening, aperture estimate reset to 100 %", t_home));
  }
  std::vector<double> tops, bottoms;
  for (double a : ep.from_pct) {
    if (a < 0.0 || a + ep.step_pct > 100.0) throw std::invalid_argument(fmt::format("operating point {} % out of range", a));
    tops.push_back(a + ep.step_pct);
    bottoms.push_back(a);
  }
  std::sort(tops.rbegin(), tops.rend());
  std::sort(bottoms.begin(), bottoms.end());
  Record sweep;
  auto move_to = [&](double a) {
    const double t = travel_s(s.aperture_estimate(), a) + ep.settle_s;
    s.hold(std::max(0.0, t - ep.pre_s), a);
    s.hold(ep.pre_s, a, &sweep);
  };
  auto step_to = [&](int dir, double from, double to) {
    Segment seg;
    seg.kind = "reaction";
    seg.direction = dir;
    seg.from = from;
    seg.to = to;
    seg.amplitude = std::fabs(to - from);
    seg.t_cmd_s = s.cycle(to, &sweep).t_s;
    s.hold(ep.post_s - s.dt_s(), to, &sweep);
    seg.t_end_s = s.now_s();
    r.steps.push_back(std::move(seg));
  };
  // Closing sweep, approached from above: at rest on the closing branch (hysteresis, 000 Fig. 7).
  move_to(tops.front());
  for (double a : tops) step_to(-1, a, a - ep.step_pct);
  // Opening sweep, approached from below.
  move_to(std::max(0.0, bottoms.front() - ep.step_pct));
  move_to(bottoms.front());
  for (double a : bottoms) step_to(1, a, a + ep.step_pct);
  s.release(0.1);
  for (auto& seg : r.steps) seg.rec = sweep.slice(seg.t_cmd_s - ep.pre_s, seg.t_cmd_s + ep.post_s - 0.5 * s.dt_s());
  r.log.push_back(fmt::format("reaction: {} steps of {:.0f} % (closing from {:.0f} %, opening from {:.0f} %)",
                              r.steps.size(), ep.step_pct, tops.front(), bottoms.front()));
  analyze_rig_b(r, ap, cfg);
  return r;
}

void analyze_rig_b(RigBResults& r, const RigBAnalysisParams& ap, const daemon::RigConfig& cfg) {
  const double detune = ap.detune;
  r.detune = detune;
  r.reaction.clear();
  for (const auto& seg : r.steps) r.reaction.push_back(analysis("reaction", [&] { return analyze_reaction_step(seg, ap); }));
  // The config's band layout (000 Table 3: 14–7 and 7–6 bar), or one band per step.
  auto bands_of = [&](const std::vector<control::GainBand>& cfg_bands, int dir) {
    std::vector<std::pair<double, double>> b;
    for (const auto& g : cfg_bands) b.emplace_back(g.p_from_bar, g.p_to_bar);
    if (b.empty())
      for (const auto& q : r.reaction)
        if (q.direction == dir) b.emplace_back(q.p_from_bar, q.p_to_bar);
    return b;
  };
  const auto& sched = cfg.controllers.gain_scheduled.schedule;
  analysis("gain schedule", [&] {
    r.opening = tune_bands(r.reaction, 1, bands_of(sched.opening, 1), detune);
    r.closing = tune_bands(r.reaction, -1, bands_of(sched.closing, -1), detune);
    r.mean_all = mean_model(r.reaction, 0);
    r.mean_opening = mean_model(r.reaction, 1);
    r.mean_closing = mean_model(r.reaction, -1);
    r.pi_all = table1_pi(r.mean_all, detune);
    r.pi_opening = table1_pi(r.mean_opening, detune);
    r.pi_closing = table1_pi(r.mean_closing, detune);
    return 0;
  });
}

}  // namespace spray::tune
