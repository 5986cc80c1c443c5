#include "spray/control/section_change_compensator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spray::control {
namespace {

// Root of f on [a, b] by bisection (f continuous, signs differ at the ends); 48 halvings resolve
// any valve position to far below a millidegree. Falls back to the end nearer a root.
template <typename F>
double bisect(F f, double a, double b, int halvings = 48) noexcept {
  double fa = f(a);
  const double fb = f(b);
  if (!(fa * fb <= 0.0)) return std::fabs(fa) <= std::fabs(fb) ? a : b;
  for (int i = 0; i < halvings; ++i) {
    const double m = 0.5 * (a + b);
    const double fm = f(m);
    if ((fm <= 0.0) == (fa <= 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

}  // namespace

AngleMapModel::AngleMapModel(const ValveMapParams& map, const SectionBalanceParams& balance)
    : map_(map), balance_(balance) {}

double AngleMapModel::position_for(double p_bar, double n) const noexcept {
  return map_.angle_deg(balance_.nominal_pressure_bar(std::max(p_bar, 0.0), n));
}

double AngleMapModel::pressure_at(double x_deg, double n) const noexcept {
  return balance_.pressure_bar(map_.pressure_bar(x_deg), n);
}

ApertureMapModel::ApertureMapModel(StaticMapFeedforwardParams map, const SectionBalanceParams& balance)
    : map_(std::move(map)), balance_(balance) {
  if (!map_.enabled()) throw std::invalid_argument("section_compensation: the aperture map is empty");
}

double ApertureMapModel::position_for(double p_bar, double n) const noexcept {
  return map_.aperture_pct(balance_.nominal_pressure_bar(std::max(p_bar, 0.0), n));
}

double ApertureMapModel::pressure_at(double aperture_pct, double n) const noexcept {
  return balance_.pressure_bar(map_.pressure_bar(aperture_pct), n);
}

SectionChangeCompensator::SectionChangeCompensator(const SectionCompensationParams& p,
                                                   std::unique_ptr<ValvePositionModel> model)
    : p_(p), model_(std::move(model)) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("section_compensation.") + what);
  };
  require(model_ != nullptr, "needs a valve model");
  require(std::isfinite(p.max_lead_s) && p.max_lead_s >= 0.0 && p.max_lead_s <= 2.0,
          "max_lead_s must be in [0, 2]");
  require(std::isfinite(p.ceiling_bar) && p.ceiling_bar > 0.0, "ceiling_bar must be > 0");
  require(std::isfinite(p.section_switch_s) && p.section_switch_s >= 0.0 && p.section_switch_s <= 5.0,
          "section_switch_s must be in [0, 5]");
  require(std::isfinite(p.delay_raise_s) && p.delay_raise_s >= 0.0, "delay_raise_s must be >= 0");
  require(std::isfinite(p.delay_lower_s) && p.delay_lower_s >= 0.0, "delay_lower_s must be >= 0");
  require(std::isfinite(p.handback_s) && p.handback_s >= 0.0, "handback_s must be >= 0");
}

bool SectionChangeCompensator::begin(double t, double n_from, double n_to, double p_set,
                                     double x_now, double rate, int raise_sign,
                                     double ramp_dead_s, double ramp_switch_s,
                                     double dead_minus_s, double dead_plus_s,
                                     double hold_s) noexcept {
  active_ = false;
  gated_ = switched_ = onset_seen_ = false;
  seen0_ = std::numeric_limits<double>::quiet_NaN();
  switch_s_ = std::isfinite(ramp_switch_s) && ramp_switch_s >= 0.0 ? std::min(ramp_switch_s, 5.0)
                                                                   : p_.section_switch_s;
  dead_s_ = std::isfinite(ramp_dead_s) && ramp_dead_s >= 0.0 ? std::min(ramp_dead_s, 5.0) : 0.0;
  if (n_ramps_ > 0) {
    // The envelope of the valves' own ramps.
    double first = 1e9, last = 0.0;
    for (int i = 0; i < n_ramps_; ++i) {
      const SectionRamp& r = ramps_[static_cast<std::size_t>(i)];
      first = std::min(first, r.dead_s);
      last = std::max(last, r.dead_s + r.switch_s);
    }
    dead_s_ = first;
    switch_s_ = last - first;
  }
  const auto window = [](double w) { return std::isfinite(w) && w > 0.0 ? std::min(w, 5.0) : 0.0; };
  valve_wait_s_ = 0.0;
  dead_minus_s_ = std::min(window(dead_minus_s), dead_s_);
  dead_plus_s_ = window(dead_plus_s);
  if (!p_.enabled || !(n_from > 0.0) || !(n_to > 0.0) || n_from == n_to || !(p_set > 0.0) ||
      !std::isfinite(t) || !std::isfinite(x_now) || !(rate > 0.0) || !std::isfinite(rate))
    return false;
  // The plan is made in the model's coordinates and applied as moves relative to where the valve
  // is now: an offset between the map and the rig (wear, a rig that is not its model, Rig B's
  // hysteresis) does not matter, only the map's slope between the two nozzle counts.
  const ValvePositionModel& m = *model_;
  const double xm_from = m.position_for(p_set, n_from);
  const double xm_to = m.position_for(p_set, n_to);
  const double dx = xm_to - xm_from;
  if (!std::isfinite(dx) || std::fabs(dx) < 1e-6) return false;  // nothing for the valve to do
  const int dir = dx > 0.0 ? 1 : -1;
  delay_s_ = dir * raise_sign > 0 ? p_.delay_raise_s : p_.delay_lower_s;
  follow_delay_s_ = delay_s_;
  const bool closing = n_to < n_from;
  // The return valve at its plausible worst: its delay anywhere in [h_lo, h_hi], and it moves
  // k_slow to k_fast times what the model says of a full-voltage drive. Closing sections risk an
  // over-pressure from a late or slow valve, opening ones from an early or fast valve.
  // Speeds are real move / the actuator's estimate: k_learnt_ is measured on the past changes
  // (1 until then); the speed margin narrows to kLearntSpeedMargin once one has been measured.
  const bool worst = p_.delay_margin_frac > 0.0 || p_.speed_margin_frac > 0.0;
  const double h_lo = delay_s_ * (1.0 - std::min(p_.delay_margin_frac, 1.0));
  const double h_hi = delay_s_ * (1.0 + p_.delay_margin_frac);
  const double k_nom = k_learnt_;
  const double k_margin = k_moves_ > 0 ? std::min(kLearntSpeedMargin, p_.speed_margin_frac) : p_.speed_margin_frac;
  const double k_fast = k_nom * (1.0 + k_margin);
  const double k_slow = k_nom * std::max(1.0 - k_margin, 0.1);

  SectionChangePlan& pl = plan_;
  pl = SectionChangePlan{};
  pl.t_request_s = t;
  pl.n_from = n_from;
  pl.n_to = n_to;
  pl.p_set_bar = p_set;
  offset_ = x_now - xm_from;
  pl.x_from = x_now;
  pl.x_mid = x_now;
  const auto p_from = [&](double xm) { return m.pressure_at(xm, n_from); };
  const auto p_to = [&](double xm) { return m.pressure_at(xm, n_to); };
  const double ceiling = std::max(p_.ceiling_bar, p_set);
  // The drive: to x_to, but far enough that a slow valve takes the new nozzles below the ceiling
  // (closing), and short enough that a fast one does not take them above it (opening).
  double drive = std::fabs(dx) / k_nom;
  const double d_ceil = dir * (m.position_for(ceiling, n_to) - xm_from);
  if (std::isfinite(d_ceil) && d_ceil > 0.0)
    drive = closing ? std::max(drive, d_ceil / k_slow) : std::min(drive, d_ceil / k_fast);
  pl.x_to = x_now + dir * drive;
  scale_ = drive / std::fabs(dx);
  const double travel_s = drive / rate;
  // A closing ramp under half the return valve's travel is a step to it as well: it is planned
  // as an instant switch, aimed with the learnt delay.
  const bool step_like = p_.learn_delay && switch_s_ <= 0.5 * travel_s;
  const bool above_ceiling = p_to(xm_from + dir * k_slow * rate * switch_s_) > ceiling;
  double fast_end_s = -1.0;  // step-like closing ramp: its fast end's finish after the command
  if (switch_s_ > 0.0 && closing && travel_s / k_slow > switch_s_ && (step_like || above_ceiling)) {
    // Closing valves faster than the return valve can follow, with the new nozzles' pressure
    // above the ceiling by the time they are closed: plan it as an instant switch somewhere in
    // the ramp's span, which keeps that end below the ceiling.
    dead_minus_s_ += 0.5 * switch_s_;
    dead_plus_s_ += 0.5 * switch_s_;
    dead_s_ += 0.5 * switch_s_;
    const double hold = std::isfinite(hold_s) ? std::min(hold_s, 5.0) : 0.0;
    if (!above_ceiling && hold > dead_s_ + 0.5 * switch_s_) {
      // A step-like ramp: the switch is aimed at the middle of the valves' whole plausible span
      // (from the fast end's finish to the slowest), as for instant valves.
      const double first = dead_s_ - dead_minus_s_, end_fast = dead_s_ + 0.5 * switch_s_;
      dead_s_ = 0.5 * (end_fast + hold);
      dead_minus_s_ = dead_s_ - first;
      dead_plus_s_ = hold - dead_s_;
    }
    // The new nozzles are all closed no sooner than the fast end's ramps have finished (the
    // instant path's early end too: the total's lower bound). Over so short a ramp the nozzles
    // raise the pressure far faster than the return valve lowers it, so that is its highest.
    fast_end_s = dead_s_ - dead_minus_s_ + switch_s_;
    switch_s_ = 0.0;
    n_ramps_ = 0;
  }

  if (switch_s_ <= 0.0) {
    // Instant section valves: the split with equal deviations either side of the switch,
    // p_from(x) − p_set = p_set − p_to(x).
    double xm_mid = bisect([&](double x) { return p_from(x) + p_to(x) - 2.0 * p_set; }, xm_from, xm_to);
    // Neither side above the ceiling: slide the split toward the end that keeps it.
    const auto excess = [&](double x) { return std::max(p_from(x), p_to(x)) - ceiling; };
    if (excess(xm_mid) > 0.0) {
      const double safe_end = excess(xm_from) <= excess(xm_to) ? xm_from : xm_to;
      xm_mid = excess(safe_end) <= 0.0 ? bisect(excess, xm_mid, safe_end) : safe_end;
    }
    pl.x_mid = offset_ + xm_mid;
    // The valves switch dead_s after their command: command them that much earlier. The return
    // valve's delay is the one learnt from the pressure where a change has shown it.
    const double h_aim = p_.learn_delay ? aim_delay_s(dir * raise_sign > 0) : delay_s_;
    const double lead_split = std::min(p_.max_lead_s, h_aim + std::fabs(xm_mid - xm_from) / (k_nom * rate));
    if (dead_minus_s_ <= 0.0 && dead_plus_s_ <= 0.0 && !worst) {
      pl.lead_s = std::max(0.0, lead_split - dead_s_);
    } else {
      // The switch comes somewhere in [lead + d_early, lead + d_late]: aim the split at the
      // expected switch, then keep the late end's old nozzles and the early end's new ones below
      // the ceiling, with the return valve at its worst for each: the old nozzles with the
      // furthest it may have got, the new ones with the least.
      const double d_early = dead_s_ - dead_minus_s_, d_late = dead_s_ + dead_plus_s_;
      const auto seen = [&](double tau, double h, double k) {
        return xm_from + dir * k * rate * std::clamp(tau - h, 0.0, travel_s);
      };
      double lead = lead_split - dead_s_;
      const auto late_excess = [&](double l) { return p_from(seen(l + d_late, h_lo, k_fast)) - ceiling; };
      const auto early_excess = [&](double l) { return p_to(seen(l + d_early, h_hi, k_slow)) - ceiling; };
      const double span = travel_s / k_slow + d_late + h_hi;
      const bool late_binds = late_excess(lead) > 0.0;
      const double lead_aimed = lead;
      if (late_binds) lead = bisect(late_excess, lead - span, lead);
      else if (early_excess(lead) > 0.0) lead = bisect(early_excess, lead, lead + span);
      // The late end needs the switch before the request: the return valve waits instead.
      if (late_binds) valve_wait_s_ = std::max(0.0, -lead);
      pl.lead_s = std::clamp(lead, 0.0, p_.max_lead_s);
      // Closing with the new nozzles above the ceiling at the start: the switch waits, from the
      // lead aimed at, until the measured pressure shows the return valve past the point where
      // the new nozzles hold the ceiling (as the pressure will show it right after the switch,
      // whatever the valve's delay and speed). Without a measurement: the worst valve's lead.
      gated_ = worst && closing && d_ceil > 0.0 && !late_binds;
      if (gated_) {
        lead_worst_s_ = pl.lead_s;
        d_early_s_ = std::max(d_early, fast_end_s);
        // A step-like ramp is aimed for its fast end's finish: the gate holds the rest.
        pl.lead_s = std::clamp(lead_aimed + dead_s_ - std::max(dead_s_, fast_end_s), 0.0, p_.max_lead_s);
        d_ceil_ = d_ceil;
      }
    }
  } else {
    // Ramping section valves: the valve follows them one delay ahead, the longest plausible
    // delay when closing (never behind the ramp), the shortest when opening (never ahead). A ramp
    // faster than the valve can follow starts the valve earlier by half the shortfall.
    // Only where the worst valve would take the pressure above the ceiling on the identified
    // valve's plan: elsewhere that plan costs nothing and follows the ramp closer.
    // Once the instant plans' onsets have learnt this direction's delay, on the side the margin
    // guards against (shorter when closing: the valve leads the ramp; longer when opening) by
    // more than the onset's noise, the ramps follow it within kLearntDelaySpanS instead.
    const std::size_t hd = dir * raise_sign > 0 ? 1 : 0;
    const double h_l = h_learnt_[hd];
    const bool use_l = p_.learn_delay && h_samples_[hd] > 0 && std::isfinite(h_l) &&
                       (closing ? delay_s_ - h_l : h_l - delay_s_) > kDelayResolutionS;
    const double h_f = use_l ? h_l : delay_s_;
    const double r_lo = use_l ? std::max(0.0, h_l - kLearntDelaySpanS) : h_lo;
    const double r_hi = use_l ? h_l + kLearntDelaySpanS : h_hi;
    follow_delay_s_ = h_f;
    const double shortfall_s = std::max(0.0, travel_s - switch_s_);
    const auto lead_for = [&](double h) {
      return std::max(0.0, std::min(p_.max_lead_s, h + 0.5 * shortfall_s) - dead_s_);
    };
    pl.lead_s = lead_for(h_f);
    dir_ = dir;
    closing_ = closing;
    // Following a ramp in steps of 4 ms at full voltage: a slower drive would move a valve whose
    // dead zone is not the model's by much more than the speed margin (or not at all).
    quantum_ = worst ? 0.004 * rate : 0.0;
    safe_rounding_ = false;
    const double drive_scale = scale_;
    scale_ = 1.0 / k_nom;
    follow_t0_s_ = pl.lead_s + dead_s_ - follow_delay_s_;
    if (worst && worst_ramp_pressure_bar(closing ? k_slow : k_fast, closing ? r_hi : r_lo, rate) > ceiling) {
      safe_rounding_ = true;
      scale_ = drive_scale;
      // The valve leads (closing) or trails (opening) the ramp by no more than the worst valve
      // needs: the follow delay between the identified one and the worst's.
      const double k_w = closing ? k_slow : k_fast, h_w = closing ? r_hi : r_lo;
      const auto excess = [&](double f) {
        follow_delay_s_ = f;
        pl.lead_s = lead_for(f);
        follow_t0_s_ = pl.lead_s + dead_s_ - f;
        return worst_ramp_pressure_bar(k_w, h_w, rate) - ceiling;
      };
      const double f_w = closing ? r_hi + 0.05 : r_lo;
      double f = f_w;
      if (excess(f_w) <= 0.0 && excess(h_f) > 0.0) {
        // Ten halvings (0.1 % of the window) keep this in the loop's budget; the safe end is kept.
        double lo = h_f, hi = f_w;
        for (int i = 0; i < 10; ++i) {
          const double mid = 0.5 * (lo + hi);
          (excess(mid) > 0.0 ? lo : hi) = mid;
        }
        f = hi;
        (void)excess(f);
      } else {
        (void)excess(f);
      }
    }
    pl.x_to = x_now + dir * scale_ * std::fabs(dx);
  }
  // The return valve's delay shows in the pressure's onset while the old nozzles are open.
  h_observing_ = p_.learn_delay && switch_s_ <= 0.0;
  h_index_ = dir * raise_sign > 0 ? 1 : 0;
  h_base_ = std::numeric_limits<double>::quiet_NaN();
  h_base_sum_ = 0.0;
  h_base_n_ = 0;
  h_release_t_ = std::numeric_limits<double>::infinity();
  h_d_early_s_ = dead_s_ - dead_minus_s_;
  h_feedback_t_ = std::numeric_limits<double>::infinity();
  h_after_switch_ = h_looked_ = false;
  h_detect_s_ = -1.0;
  k_slow_ = k_slow;
  h_lo_ = h_lo;
  dir_ = dir;
  closing_ = closing;
  // Re-timing from the pressure: ramps all in one direction (the sum of the nozzles is then
  // monotonic in time). Closing: up to the slowest plausible end; opening: half the ramp.
  est_ = est_tau_ = retime_s_ = 0.0;
  est_slot_ = -1;
  bool one_way = true;
  for (int i = 0; i < n_ramps_; ++i)
    one_way &= (ramps_[static_cast<std::size_t>(i)].nozzles < 0.0) == closing;
  // Opening, only on ramps of at least kRetimeOpenMinS: on a shorter one the advanced return
  // valve catches up at full voltage and, at its fast and early corner, overshoots (6.57 bar on
  // 0.2-s valves at 2.8 m/s).
  retiming_ = p_.retime_from_pressure && switch_s_ > 0.0 && one_way && (closing || switch_s_ >= kRetimeOpenMinS);
  observing_ = switch_s_ > 0.0 && one_way;
  onset_ = OnsetSample{};
  retime_cap_s_ = closing ? std::max(0.0, (std::isfinite(hold_s) ? std::min(hold_s, 10.0) : 0.0) - dead_s_ - switch_s_)
                          : dead_s_;
  // Where the valve is as the sensor sees it (one delay late) at the switch.
  const double seen_at_switch_s = std::clamp(pl.lead_s + dead_s_ - delay_s_ - valve_wait_s_, 0.0, travel_s);
  const double xm_switch = xm_from + dir * rate * seen_at_switch_s;
  pl.p_before_switch_bar = p_from(xm_switch);
  pl.p_after_switch_bar = p_to(xm_switch);
  pl.handback_at_s =
      t + std::max(pl.lead_s + dead_s_ + switch_s_, valve_wait_s_ + delay_s_ + travel_s) + p_.handback_s;
  handback_nominal_s_ = pl.handback_at_s;
  held_ = std::isfinite(hold_s) && hold_s > 0.0;
  if (held_)
    pl.handback_at_s = std::max(pl.handback_at_s, t + pl.lead_s + std::min(hold_s, 10.0) + p_.handback_s);
  // The closing move: once the sensor has seen the end of the drive even with the longest delay,
  // the measured pressure says where the valve really is; one more move corrects it.
  correcting_ = worst;
  corrected_ = false;
  correct_at_s_ = t + std::max(pl.lead_s + dead_s_ + switch_s_, valve_wait_s_ + h_hi + travel_s) + p_.handback_s;
  if (correcting_ && !held_) pl.handback_at_s = std::max(pl.handback_at_s, correct_at_s_ + 1e-6);
  k_fast_ = k_fast;
  h_hi_ = h_hi;
  raise_sign_ = raise_sign;
  rate_ = rate;
  last_target_ = x_now;
  hb_x_ = x_now;
  hb_t_ = still_since_s_ = t;
  settled_ = false;
  active_ = true;
  return true;
}

void SectionChangeCompensator::set_section_ramps(const SectionRamp* ramps, int n) noexcept {
  n_ramps_ = 0;
  if (ramps == nullptr) return;
  for (int i = 0; i < n && n_ramps_ < kMaxSectionRamps; ++i) {
    const SectionRamp& r = ramps[i];
    if (!std::isfinite(r.nozzles) || !std::isfinite(r.dead_s) || !std::isfinite(r.switch_s)) continue;
    ramps_[static_cast<std::size_t>(n_ramps_++)] = {r.nozzles, std::clamp(r.dead_s, 0.0, 5.0),
                                                    std::clamp(r.switch_s, 0.0, 5.0)};
  }
}

double SectionChangeCompensator::ramp_target(double tau_s) const noexcept {
  double n = 0.0;
  if (n_ramps_ > 0) {
    // τ counts from the first valve's start (command + dead_s_).
    const double since_command = tau_s + dead_s_;
    n = plan_.n_from;
    for (int i = 0; i < n_ramps_; ++i) {
      const SectionRamp& r = ramps_[static_cast<std::size_t>(i)];
      const double x = since_command - r.dead_s;
      n += r.nozzles * (r.switch_s > 0.0 ? std::clamp(x / r.switch_s, 0.0, 1.0) : (x >= 0.0 ? 1.0 : 0.0));
    }
  } else {
    const double f = switch_s_ > 0.0 ? std::clamp(tau_s / switch_s_, 0.0, 1.0) : 1.0;
    n = plan_.n_from + (plan_.n_to - plan_.n_from) * f;
  }
  return offset_ + model_->position_for(plan_.p_set_bar, n);
}

void SectionChangeCompensator::sections_settled(double t) noexcept {
  if (active_ && switched_ && std::isinf(h_feedback_t_)) h_feedback_t_ = t;
  if (!active_ || settled_ || t - plan_.t_request_s < plan_.lead_s) return;
  settled_ = true;
  // The valve finishes its move to x_to, the sensor sees it one delay later, then the filters.
  const double finish_s = std::fabs(plan_.x_to - last_target_) / rate_;
  plan_.handback_at_s = std::max(handback_nominal_s_, std::min(plan_.handback_at_s,
                                                               t + delay_s_ + finish_s + p_.handback_s));
  if (correcting_) {
    // The nozzles act at once; a move still to make is seen one delay after it.
    correct_at_s_ = std::max(correct_at_s_, t + (finish_s > 0.0 ? h_hi_ + finish_s : 0.0) + p_.handback_s);
    plan_.handback_at_s = std::max(plan_.handback_at_s, correct_at_s_ + 1e-6);
  }
}

double SectionChangeCompensator::follow_target(double tau) const noexcept {
  // The valve's own schedule: from max(0, lead + dead − delay) for the ramp's length (shorter
  // when the lead was capped below the delay), so the sensor sees it as the nozzles ramp.
  const double start = std::max(0.0, follow_t0_s_);
  const double end = follow_t0_s_ + switch_s_;
  const double x = end > start
      ? ramp_target(switch_s_ * std::clamp((tau - start) / (end - start), 0.0, 1.0))
      : plan_.x_to;
  // The drive's share of the model's move; in whole steps, rounded to the safe side: ahead of
  // the ramp when closing, behind it when opening.
  const double total = std::fabs(plan_.x_to - plan_.x_from);
  double d = scale_ * dir_ * (x - plan_.x_from);
  if (quantum_ > 0.0)
    d = quantum_ * (!safe_rounding_ ? std::round(d / quantum_)
                                    : closing_ ? std::ceil(d / quantum_) : std::floor(d / quantum_));
  return plan_.x_from + dir_ * std::clamp(d, 0.0, total);
}

double SectionChangeCompensator::nozzles_at(double since_command_s) const noexcept {
  if (since_command_s < 0.0) return plan_.n_from;
  if (n_ramps_ > 0) {
    double n = plan_.n_from;
    for (int i = 0; i < n_ramps_; ++i) {
      const SectionRamp& r = ramps_[static_cast<std::size_t>(i)];
      const double x = since_command_s - r.dead_s;
      n += r.nozzles * (r.switch_s > 0.0 ? std::clamp(x / r.switch_s, 0.0, 1.0) : (x >= 0.0 ? 1.0 : 0.0));
    }
    return n;
  }
  const double f = switch_s_ > 0.0 ? std::clamp((since_command_s - dead_s_) / switch_s_, 0.0, 1.0)
                                   : (since_command_s >= dead_s_ ? 1.0 : 0.0);
  return plan_.n_from + (plan_.n_to - plan_.n_from) * f;
}

double SectionChangeCompensator::worst_ramp_pressure_bar(double k, double h, double rate) const noexcept {
  // The estimate follows the schedule at the model's rate; the real valve moves k times as far
  // and the sensor sees it h later, with the nozzles the plan's ramps have open by then.
  const double xm_from = plan_.x_from - offset_;
  const double dt = 0.01;
  const double horizon = plan_.lead_s + dead_s_ + switch_s_ + std::fabs(plan_.x_to - plan_.x_from) / rate;
  double est = 0.0, p_max = 0.0;
  for (double tau = 0.0; tau <= horizon; tau += dt) {
    const double want = dir_ * (follow_target(tau) - plan_.x_from);
    est += std::clamp(want - est, -rate * dt, rate * dt);
    const double n = nozzles_at(tau + h - plan_.lead_s);
    p_max = std::max(p_max, model_->pressure_at(xm_from + dir_ * k * est, n));
  }
  return p_max;
}

void SectionChangeCompensator::track_estimate(double tau) noexcept {
  // The actuator's estimate moves toward the last target at the feedforward rate (as in
  // worst_ramp_pressure_bar); kept on the grid for what the sensor sees a delay later.
  const double dt = tau - est_tau_;
  if (dt > 0.0) {
    const double want = dir_ * (last_target_ - plan_.x_from);
    est_ += std::clamp(want - est_, -rate_ * dt, rate_ * dt);
    est_tau_ = tau;
  }
  const int slot = static_cast<int>(std::floor(std::max(tau, 0.0) / kEstGridS));
  for (int k = std::max(est_slot_ + 1, slot - kEstSlots + 1); k <= slot; ++k)
    est_hist_[static_cast<std::size_t>(k % kEstSlots)] = est_;
  est_slot_ = std::max(est_slot_, slot);
}

void SectionChangeCompensator::retime(double tau, double p) noexcept {
  // The filtered pressure shows the true one filter_lag_s ago: its nozzles then, and the return
  // valve where the estimate was one identified delay before that (at the measured speed).
  const double seen_s = tau - p_.filter_lag_s;
  const double since_cmd = seen_s - plan_.lead_s;
  // Opening: a return valve that raises the pressure late and slowly (the plan's worst), so an
  // early or fast one is not taken for an early ramp.
  if (since_cmd <= 0.0 || !(p > 0.0)) return;
  const std::optional<double> shown =
      nozzles_shown(seen_s, p, closing_ ? delay_s_ : h_hi_, closing_ ? k_learnt_ : k_slow_);
  if (!shown) return;
  const double n_obs = *shown;
  // The least shift of the plan's ramps (later when closing, earlier when opening) that has as
  // many nozzles open as the pressure shows: the real valves are at least that late (closing) or
  // early (opening), and they move no faster (closing) or slower (opening) than the plan's ramps,
  // so the shifted plan still leaves at least as many nozzles open as the real ones.
  const double sign = closing_ ? 1.0 : -1.0;
  const auto more_open = [&](double a) { return nozzles_at(since_cmd - sign * a) - n_obs; };
  if (more_open(0.0) >= 0.0) return;
  double a = 0.0, b = retime_cap_s_;
  if (more_open(b) < 0.0) {
    a = b;
  } else {
    for (int i = 0; i < 12; ++i) {  // ~0.1 ms of a 0.5-s cap
      const double m = 0.5 * (a + b);
      (more_open(m) >= 0.0 ? b : a) = m;
    }
  }
  const double shift = std::max(0.0, a - kRetimeMarginS);
  retime_s_ = sign * std::max(std::fabs(retime_s_), shift);
}

std::optional<double> SectionChangeCompensator::nozzles_shown(double seen_s, double p, double h,
                                                              double k) const noexcept {
  const double tau_v = seen_s - h;
  const int slot = static_cast<int>(std::floor(tau_v / kEstGridS));
  if (tau_v >= 0.0 && (slot <= est_slot_ - kEstSlots || est_slot_ < 0)) return std::nullopt;
  const double e = tau_v < 0.0 ? 0.0 : slot > est_slot_ ? est_ : est_hist_[static_cast<std::size_t>(slot % kEstSlots)];
  const double xm = plan_.x_from - offset_ + dir_ * k * e;
  // The pressure falls as nozzles open; outside the range, the nearer end. 30 halvings: far
  // below a nozzle, and cheap enough for every cycle.
  const double n_lo = std::min(plan_.n_from, plan_.n_to), n_hi = std::max(plan_.n_from, plan_.n_to);
  return bisect([&](double n) { return model_->pressure_at(xm, n) - p; }, n_lo, n_hi, 30);
}

double SectionChangeCompensator::observed_share(double seen_s, double p, double h) const noexcept {
  const std::optional<double> n_obs = nozzles_shown(seen_s, p, h, k_learnt_);
  if (!n_obs) return kNaNBar;
  return (*n_obs - plan_.n_from) / (plan_.n_to - plan_.n_from);
}

double SectionChangeCompensator::onset_detect_s(double speed) const noexcept {
  // A move at `speed` shows kDelayOnsetDeg once the filters' unit-ramp response reaches
  // kDelayOnsetDeg / speed (linear filters, the map linear over so small a move).
  const auto& r = p_.filter_ramp_response;
  const double y = kDelayOnsetDeg / std::max(speed, 1e-9);
  double prev = 0.0;
  for (int i = 0; i < SectionCompensationParams::kRampResponseSlots; ++i) {
    const double v = r[static_cast<std::size_t>(i)];
    if (v >= y) return p_.filter_dt_s * (i + (v > prev ? (y - prev) / (v - prev) : 1.0));
    prev = v;
  }
  return p_.filter_dt_s * SectionCompensationParams::kRampResponseSlots;
}

double SectionChangeCompensator::aim_delay_s(bool raise) const noexcept {
  // A direction not measured yet takes the other's ratio to its identified delay (a rig whose
  // valve or hydraulics are slower is so both ways), else the identified delay.
  const double id_own = raise ? p_.delay_raise_s : p_.delay_lower_s;
  const double id_other = raise ? p_.delay_lower_s : p_.delay_raise_s;
  // Within kDelayResolutionS of the identified delay (the onset's noise), that one is kept.
  const double own = h_learnt_[raise ? 1 : 0], other = h_learnt_[raise ? 0 : 1];
  double h = id_own;
  if (std::isfinite(own)) h = own;
  else if (std::isfinite(other) && id_other > 0.0) h = id_own * other / id_other;
  return std::fabs(h - id_own) > kDelayResolutionS ? h : id_own;
}

double SectionChangeCompensator::filter_step_response(double since_s) const noexcept {
  // The derivative of the unit-ramp response.
  const auto& r = p_.filter_ramp_response;
  const int i = static_cast<int>(std::floor(since_s / p_.filter_dt_s));
  if (i < 0) return 0.0;
  if (i + 1 >= SectionCompensationParams::kRampResponseSlots) return 1.0;
  const double y0 = i == 0 ? 0.0 : r[static_cast<std::size_t>(i - 1)];
  return (r[static_cast<std::size_t>(i)] - y0) / p_.filter_dt_s;
}

void SectionChangeCompensator::learn_delay_from_onset(double t, double p) noexcept {
  // The return valve starts its move valve_wait after the request and its delay later; the
  // filtered pressure shows kDelayOnsetDeg of it onset_detect_s after that.
  // - Before the switch can show (its earliest plausible moment after the section command), with
  //   the old nozzles. A pressure that has not moved by then bounds the delay from below.
  // - Else after the feedback has shown the switch, with the new nozzles, less the switch's own
  //   passage through the filters (the model's jump at the start position times the filters'
  //   step response, from half a feedback period before the feedback edge). A move that already
  //   shows at the first look is not timed.
  if (!h_observing_ || !std::isfinite(p)) return;
  const ValvePositionModel& m = *model_;
  const double t_move = plan_.t_request_s + valve_wait_s_;
  // The start position: the first sample, and the mean over the first kDelayBaseS (the sensor's
  // noise) before the quickest plausible valve or the switch can show.
  if (h_base_n_ == 0 || (t - plan_.t_request_s < std::min(kDelayBaseS, 0.25 * delay_s_) &&
                         t <= h_release_t_ + h_d_early_s_)) {
    h_base_sum_ += m.position_for(std::max(p, 0.0), plan_.n_from);
    h_base_ = h_base_sum_ / ++h_base_n_;
    return;
  }
  if (!(h_detect_s_ >= 0.0)) h_detect_s_ = onset_detect_s(k_learnt_ * rate_);  // once a plan
  const double detect = h_detect_s_;
  const std::size_t i = static_cast<std::size_t>(h_index_);
  const double known = std::isfinite(h_learnt_[i]) ? h_learnt_[i] : delay_s_;
  double seen = 0.0;
  if (!h_after_switch_) {
    const double t_clean = h_release_t_ + h_d_early_s_;
    if (t > t_clean) {
      const double bound = t_clean - t_move - detect;
      // (only on a move long enough to have shown by then)
      const bool long_move = k_learnt_ * std::fabs(plan_.x_to - plan_.x_from) >= 2.0 * kDelayOnsetDeg;
      if (long_move && bound > known)
        h_learnt_[i] = std::min(bound, delay_s_ * (1.0 + 1.5 * p_.delay_margin_frac));
      h_after_switch_ = true;
      return;
    }
    seen = dir_ * (m.position_for(std::max(p, 0.0), plan_.n_from) - h_base_);
  } else {
    if (t < h_feedback_t_) return;
    // Only where the switch came well before the move can show (half the delay known).
    if (h_feedback_t_ > t_move + 0.5 * known) {
      h_observing_ = false;
      return;
    }
    const double t_switch = h_feedback_t_ - 0.5 * p_.feedback_period_s;
    const double p_from0 = m.pressure_at(h_base_, plan_.n_from), p_to0 = m.pressure_at(h_base_, plan_.n_to);
    const double transient = (p_to0 - p_from0) * (filter_step_response(t - t_switch) - 1.0);
    seen = dir_ * (m.position_for(std::max(p - transient, 0.0), plan_.n_to) - h_base_);
    const bool first_look = !h_looked_;
    h_looked_ = true;
    if (seen >= kDelayOnsetDeg && first_look) {
      h_observing_ = false;
      return;
    }
    if (t - t_move > 2.0 * delay_s_ + detect) {
      h_observing_ = false;
      return;
    }
  }
  if (seen < kDelayOnsetDeg) return;
  h_observing_ = false;
  const double h = t - t_move - detect;
  // Outside 1.5 times the plan's delay margin: an onset from something else (a valve already
  // moving, the set point changing), not this valve's delay.
  const double span = 1.5 * p_.delay_margin_frac * delay_s_;
  if (!(std::fabs(h - delay_s_) <= span)) return;
  // A sample counts once the next one agrees with it (within twice the resolution): an onset
  // from something else (the valve already moving, the set point changing) rarely repeats.
  const double pending = h_pending_[i];
  h_pending_[i] = h;
  if (!(std::fabs(h - pending) <= 2.0 * kDelayResolutionS)) return;
  h_learnt_[i] = h_samples_[i] == 0 ? 0.5 * (pending + h) : 0.5 * (known + h);
  ++h_samples_[i];
}

CompensationStep SectionChangeCompensator::step(double t, double p_measured_bar) noexcept {
  CompensationStep s{};
  onset_.valid = false;
  if (!active_) return s;
  const double tau = t - plan_.t_request_s;
  if (std::isnan(seen0_) && std::isfinite(p_measured_bar))
    seen0_ = model_->position_for(std::max(p_measured_bar, 0.0), plan_.n_from);
  s.switch_sections = switched_ || tau >= plan_.lead_s;
  if (gated_ && !switched_ && s.switch_sections) {
    if (!std::isfinite(p_measured_bar) || std::isnan(seen0_)) {
      s.switch_sections = tau >= lead_worst_s_;
    } else {
      // The filtered pressure lags the true one by filter_lag_s: while the valve still moves (it
      // stops when the estimate does, seen at least h_lo later) the true is that much further.
      const double seen = dir_ * (model_->position_for(std::max(p_measured_bar, 0.0), plan_.n_from) - seen0_);
      const double t_move = plan_.t_request_s + valve_wait_s_;
      const double t_stop = t_move + std::fabs(plan_.x_to - plan_.x_from) / rate_;
      // The move's onset in the filtered pressure bounds the delay from below: it crossed
      // kOnsetDeg no sooner than h + kOnsetDeg/(k·rate) after the move began, and no later than
      // the filters' lag after that.
      if (!onset_seen_ && seen >= kOnsetDeg) {
        onset_seen_ = true;
        h_lo_ = std::max(h_lo_, t - t_move - kOnsetDeg / (k_slow_ * rate_) - p_.filter_lag_s);
      }
      // So is it by the earliest switch, d_early after the command. A move not seen yet may
      // start as late as its longest delay: it moves from then on, not from what was seen.
      const double from = onset_seen_ ? t - p_.filter_lag_s : std::max(t - p_.filter_lag_s, t_move + h_hi_);
      const double ahead = k_slow_ * rate_ * std::max(0.0, std::min(t + d_early_s_, t_stop + h_lo_) - from);
      s.switch_sections = seen + ahead >= d_ceil_ + kGateMarginDeg || tau >= p_.max_lead_s;
    }
    if (s.switch_sections) {
      // Switched later than planned: the rest of the plan moves with it.
      const double late = std::max(0.0, tau - plan_.lead_s);
      plan_.lead_s = tau;
      plan_.handback_at_s += late;
      handback_nominal_s_ += late;
      correct_at_s_ += late;
    }
  }
  if (s.switch_sections && !switched_) h_release_t_ = t;
  if (s.switch_sections) switched_ = true;
  learn_delay_from_onset(t, p_measured_bar);
  if (correcting_ && !corrected_ && t >= correct_at_s_ && (settled_ || !held_)) {
    corrected_ = true;
    plan_.handback_at_s = t;  // the law resumes now unless the valve is far off
    // The return valve's real speed: its move as the pressure shows it against the estimate's.
    const double est_move = std::fabs(last_target_ - plan_.x_from);
    if (std::isfinite(p_measured_bar) && std::isfinite(seen0_) && est_move >= kLearnMinDeg) {
      const double moved = dir_ * (model_->position_for(std::max(p_measured_bar, 0.0), plan_.n_to) - seen0_);
      const double k = moved / est_move;
      if (std::isfinite(k) && k > 0.5 && k < 2.0) {
        k_learnt_ = k_moves_ == 0 ? k : std::sqrt(k_learnt_ * k);  // log-scale blend of 0.5
        ++k_moves_;
      }
    }
    const double dev = p_measured_bar / plan_.p_set_bar - 1.0;
    if (std::isfinite(dev) && std::fabs(dev) > kCorrectAboveFrac) {
      // Model coordinates: where the measured pressure puts the valve with the new nozzles, and
      // where it holds p_set. A move that raises the pressure is planned for the fastest valve.
      double delta = model_->position_for(plan_.p_set_bar, plan_.n_to) -
                     model_->position_for(std::max(p_measured_bar, 0.0), plan_.n_to);
      const bool raises = (delta > 0.0) == (raise_sign_ > 0);
      delta /= raises ? k_fast_ : k_learnt_;
      if (std::isfinite(delta)) {
        plan_.x_to = last_target_ + delta;
        settled_ = true;  // from here on the target is x_to
        plan_.handback_at_s = t + (raises ? p_.delay_raise_s : p_.delay_lower_s) +
                              std::fabs(delta) / rate_ + p_.handback_s;
      }
    }
  }
  {
    const double dt = std::max(0.0, t - hb_t_);
    const double step_deg = std::clamp(last_target_ - hb_x_, -rate_ * dt, rate_ * dt);
    if (std::fabs(step_deg) > 1e-9) still_since_s_ = t;
    hb_x_ += step_deg;
    hb_t_ = t;
  }
  // The valve's delay switches with its direction (rigs.md): a law that lowers the pressure less
  // than the lowering delay after a raising move shows the valve where it was that long before,
  // still short of its end. Within the band the valve is held until that has passed.
  const double dev_now = p_measured_bar / plan_.p_set_bar - 1.0;
  const bool hold_reversal = h_index_ == 1 && std::fabs(dev_now) <= kCorrectAboveFrac &&
                             t < still_since_s_ + p_.delay_lower_s * (1.0 + p_.delay_margin_frac);
  if (t >= plan_.handback_at_s && !hold_reversal) {
    active_ = false;
    s.switch_sections = true;
    return s;
  }
  s.active = true;
  if (switch_s_ <= 0.0 || settled_) {
    s.position_target = tau < valve_wait_s_ && !settled_ ? plan_.x_from : plan_.x_to;
  } else if (retiming_) {
    track_estimate(tau);
    if (switched_ && std::isfinite(p_measured_bar)) retime(tau, p_measured_bar);
    plan_.retimed_s = retime_s_;
    // Never back: a re-timed schedule waits for the ramp rather than reversing the valve.
    s.position_target = follow_target(tau - retime_s_);
    if (dir_ * (s.position_target - last_target_) < 0.0) s.position_target = last_target_;
  } else {
    if (observing_) track_estimate(tau);
    s.position_target = follow_target(tau);
  }
  if (observing_ && switch_s_ > 0.0 && !settled_ && switched_ && std::isfinite(p_measured_bar) &&
      p_measured_bar > 0.0) {
    // The ramp's onset in the pressure: an early return valve explains less of the pressure's
    // change, so the nozzles seem to move earlier; a late one, later. The two bound the onset.
    const double seen_s = tau - p_.filter_lag_s;
    onset_ = {true, seen_s - plan_.lead_s, observed_share(seen_s, p_measured_bar, h_lo_),
              observed_share(seen_s, p_measured_bar, h_hi_)};
  }
  last_target_ = s.position_target;
  return s;
}

}  // namespace spray::control
