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
double bisect(F f, double a, double b) noexcept {
  double fa = f(a);
  const double fb = f(b);
  if (!(fa * fb <= 0.0)) return std::fabs(fa) <= std::fabs(fb) ? a : b;
  for (int i = 0; i < 48; ++i) {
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

  SectionChangePlan& pl = plan_;
  pl = SectionChangePlan{};
  pl.t_request_s = t;
  pl.n_from = n_from;
  pl.n_to = n_to;
  pl.p_set_bar = p_set;
  offset_ = x_now - xm_from;
  pl.x_from = x_now;
  pl.x_to = x_now + dx;
  pl.x_mid = x_now;
  const double travel_s = std::fabs(dx) / rate;
  const auto p_from = [&](double xm) { return m.pressure_at(xm, n_from); };
  const auto p_to = [&](double xm) { return m.pressure_at(xm, n_to); };
  if (switch_s_ > 0.0 && n_to < n_from && travel_s > switch_s_ &&
      p_to(xm_from + dir * rate * switch_s_) > std::max(p_.ceiling_bar, p_set)) {
    // Closing valves faster than the return valve can follow, with the new nozzles' pressure
    // above the ceiling by the time they are closed: plan it as an instant switch somewhere in
    // the ramp's span, which keeps that end below the ceiling.
    dead_minus_s_ += 0.5 * switch_s_;
    dead_plus_s_ += 0.5 * switch_s_;
    dead_s_ += 0.5 * switch_s_;
    switch_s_ = 0.0;
    n_ramps_ = 0;
  }

  if (switch_s_ <= 0.0) {
    // Instant section valves: the split with equal deviations either side of the switch,
    // p_from(x) − p_set = p_set − p_to(x).
    double xm_mid = bisect([&](double x) { return p_from(x) + p_to(x) - 2.0 * p_set; }, xm_from, xm_to);
    // Neither side above the ceiling: slide the split toward the end that keeps it.
    const double ceiling = std::max(p_.ceiling_bar, p_set);
    const auto excess = [&](double x) { return std::max(p_from(x), p_to(x)) - ceiling; };
    if (excess(xm_mid) > 0.0) {
      const double safe_end = excess(xm_from) <= excess(xm_to) ? xm_from : xm_to;
      xm_mid = excess(safe_end) <= 0.0 ? bisect(excess, xm_mid, safe_end) : safe_end;
    }
    pl.x_mid = offset_ + xm_mid;
    // The valves switch dead_s after their command: command them that much earlier.
    const double lead_split = std::min(p_.max_lead_s, delay_s_ + std::fabs(xm_mid - xm_from) / rate);
    if (dead_minus_s_ <= 0.0 && dead_plus_s_ <= 0.0) {
      pl.lead_s = std::max(0.0, lead_split - dead_s_);
    } else {
      // The switch comes somewhere in [lead + d_early, lead + d_late]: aim the split at the
      // expected switch, then keep the late end's old nozzles and the early end's new ones below
      // the ceiling.
      const double d_early = dead_s_ - dead_minus_s_, d_late = dead_s_ + dead_plus_s_;
      const auto seen = [&](double tau) {
        return xm_from + dir * rate * std::clamp(tau - delay_s_, 0.0, travel_s);
      };
      double lead = lead_split - dead_s_;
      const auto late_excess = [&](double l) { return p_from(seen(l + d_late)) - ceiling; };
      const auto early_excess = [&](double l) { return p_to(seen(l + d_early)) - ceiling; };
      const double span = travel_s + d_late + delay_s_;
      const bool late_binds = late_excess(lead) > 0.0;
      if (late_binds) lead = bisect(late_excess, lead - span, lead);
      else if (early_excess(lead) > 0.0) lead = bisect(early_excess, lead, lead + span);
      // The late end needs the switch before the request: the return valve waits instead.
      if (late_binds) valve_wait_s_ = std::max(0.0, -lead);
      pl.lead_s = std::clamp(lead, 0.0, p_.max_lead_s);
    }
  } else {
    // Ramping section valves: the valve follows them one delay ahead. A ramp faster than the
    // valve can follow starts the valve earlier by half the shortfall.
    const double shortfall_s = std::max(0.0, travel_s - switch_s_);
    pl.lead_s = std::max(0.0, std::min(p_.max_lead_s, delay_s_ + 0.5 * shortfall_s) - dead_s_);
  }
  // Where the valve is as the sensor sees it (one delay late) at the switch.
  const double seen_at_switch_s = std::clamp(pl.lead_s + dead_s_ - delay_s_ - valve_wait_s_, 0.0, travel_s);
  const double xm_switch = xm_from + dir * rate * seen_at_switch_s;
  pl.p_before_switch_bar = p_from(xm_switch);
  pl.p_after_switch_bar = p_to(xm_switch);
  pl.handback_at_s =
      t + std::max(pl.lead_s + dead_s_ + switch_s_, valve_wait_s_ + delay_s_ + travel_s) + p_.handback_s;
  handback_nominal_s_ = pl.handback_at_s;
  if (std::isfinite(hold_s) && hold_s > 0.0)
    pl.handback_at_s = std::max(pl.handback_at_s, t + pl.lead_s + std::min(hold_s, 10.0) + p_.handback_s);
  rate_ = rate;
  last_target_ = x_now;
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
  if (!active_ || settled_ || t - plan_.t_request_s < plan_.lead_s) return;
  settled_ = true;
  // The valve finishes its move to x_to, the sensor sees it one delay later, then the filters.
  const double finish_s = std::fabs(plan_.x_to - last_target_) / rate_;
  plan_.handback_at_s = std::max(handback_nominal_s_, std::min(plan_.handback_at_s,
                                                               t + delay_s_ + finish_s + p_.handback_s));
}

CompensationStep SectionChangeCompensator::step(double t) noexcept {
  CompensationStep s{};
  if (!active_) return s;
  const double tau = t - plan_.t_request_s;
  s.switch_sections = tau >= plan_.lead_s;
  if (t >= plan_.handback_at_s) {
    active_ = false;
    s.switch_sections = true;
    return s;
  }
  s.active = true;
  if (switch_s_ <= 0.0 || settled_) {
    s.position_target = tau < valve_wait_s_ && !settled_ ? plan_.x_from : plan_.x_to;
  } else {
    // The valve's own schedule: from max(0, lead + dead − delay) for the ramp's length (shorter
    // when the lead was capped below the delay), so the sensor sees it as the nozzles ramp.
    const double start = std::max(0.0, plan_.lead_s + dead_s_ - delay_s_);
    const double end = plan_.lead_s + dead_s_ - delay_s_ + switch_s_;
    s.position_target = end > start
        ? ramp_target(switch_s_ * std::clamp((tau - start) / (end - start), 0.0, 1.0))
        : plan_.x_to;
  }
  last_target_ = s.position_target;
  return s;
}

}  // namespace spray::control
