#include "spray/field/section_planner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::field {

namespace {
constexpr double kSameInstantS = 1e-4;  // switches closer than this are one command
}  // namespace

void validate(const SectionControlParams& p) {
  auto bad = [](const char* key, const char* what) {
    throw std::invalid_argument(std::string("section_control.") + key + ": " + what);
  };
  if (!(p.coverage_threshold > 0.0 && p.coverage_threshold <= 1.0)) bad("coverage_threshold", "must be in (0, 1]");
  if (!(p.lookahead_on_margin_s >= 0.0 && p.lookahead_on_margin_s <= 5.0)) bad("lookahead_on_margin_s", "must be in [0, 5] s");
  if (!(p.lookahead_off_margin_s >= 0.0 && p.lookahead_off_margin_s <= 5.0)) bad("lookahead_off_margin_s", "must be in [0, 5] s");
  if (!(p.horizon_s > 0.0 && p.horizon_s <= 5.0)) bad("horizon_s", "must be in (0, 5] s");
  if (!(p.resolution_m > 0.0 && p.resolution_m <= 1.0)) bad("resolution_m", "must be in (0, 1] m");
  if (!(p.scan_step_m >= p.resolution_m && p.scan_step_m <= 2.0)) bad("scan_step_m", "must be in [resolution_m, 2] m");
  if (!(p.min_speed_mps >= 0.0)) bad("min_speed_mps", "must be >= 0");
  if (!(p.reversal_min_m >= 0.0 && p.reversal_min_m <= 5.0)) bad("reversal_min_m", "must be in [0, 5] m");
  if (!(p.reopen_min_m >= 0.0 && p.reopen_min_m <= 10.0)) bad("reopen_min_m", "must be in [0, 10] m");
}

SectionPlanner::SectionPlanner(const FieldMap& map, const BoomFootprint& boom, SectionControlParams params)
    : map_(map), boom_(boom), params_(params), last_switch_t_(static_cast<std::size_t>(boom.sections()), -1e300) {
  validate(params_);
}

bool SectionPlanner::wants_on(int, Vec2 left, Vec2 right, const CoverageMap& coverage,
                              Vec2 ahead) const noexcept {
  const Vec2 centre = 0.5 * (left + right);
  const int out = int{!map_.sprayable(left)} + int{!map_.sprayable(centre)} + int{!map_.sprayable(right)};
  if (params_.partly_out == PartlyOutRule::EitherEdgeOut ? out > 0 : out == 3) return false;
  return coverage.covered_fraction(left + ahead, right + ahead) < params_.coverage_threshold;
}

double SectionPlanner::rate_for(Vec2 antenna, double heading_rad) const noexcept {
  double sum = 0.0, width = 0.0;
  for (int i = 0; i < boom_.sections(); ++i) {
    const SectionEdges e = boom_.section(i, antenna, heading_rad);
    const double r = map_.rate_at(0.5 * (e.left + e.right));
    if (r <= 0.0) continue;
    sum += r * boom_.section_width_m(i);
    width += boom_.section_width_m(i);
  }
  return width > 0.0 ? sum / width : -1.0;  // -1: no section over ground with a rate
}

template <class F>
double SectionPlanner::first_change(F&& f, bool now_value, double t0, double t1, double speed) const {
  if (f(t0) != now_value) return t0;
  const double dt_scan = params_.scan_step_m / speed, dt_res = params_.resolution_m / speed;
  double lo = t0;
  for (double hi = std::min(t1, t0 + dt_scan);; hi = std::min(t1, hi + dt_scan)) {
    if (f(hi) != now_value) {
      while (hi - lo > dt_res) {  // bisection: f(lo) == now, f(hi) != now
        const double mid = 0.5 * (lo + hi);
        (f(mid) != now_value ? hi : lo) = mid;
      }
      return hi;
    }
    if (hi >= t1) return std::nan("");
    lo = hi;
  }
}

SectionMask SectionPlanner::mask_at(double t_s) const noexcept {
  SectionMask m = mask_;
  for (auto it = pending_.rbegin(); it != pending_.rend(); ++it)  // pending_ is in time order
    if (it->t > t_s + kSameInstantS) m = it->on ? (m & ~(SectionMask{1} << it->section)) : (m | (SectionMask{1} << it->section));
  return m;
}

PlanOutput SectionPlanner::plan(const Fix& fix, const CoverageMap& coverage, const Leads& leads,
                                const OperatorInput& op) {
  PlanOutput out;
  const int n = boom_.sections();
  if (op.mode == SectionMode::Manual) {  // the operator's own commands drive the daemon
    mask_ = op.master_on ? op.enabled & ((n >= 64) ? ~SectionMask{0} : (SectionMask{1} << n) - 1) : 0;
    pending_.clear();
    return out;
  }
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(), [&](const Switch& w) { return w.t < fix.t_s; }),
                 pending_.end());
  if (!(fix.speed_mps >= params_.min_speed_mps) || !std::isfinite(fix.speed_mps)) return out;
  const Vec2 dir = heading_vector(fix.heading_rad);
  auto pose = [&](double tau) { return fix.antenna + (fix.speed_mps * (tau - fix.t_s)) * dir; };
  // The nozzle line is judged no nearer than 0.75 cell ahead of where the boom is now: closer,
  // the cell under it may be one the boom has just painted (cells are painted by their centres).
  const double t_clear = fix.t_s + 0.75 * coverage.cell_m() / fix.speed_mps;

  struct Event {
    double t;
    int section;
    bool on;
  };
  std::array<Event, kMaxSections> events{};
  int ne = 0;
  for (int i = 0; i < n; ++i) {
    const SectionMask bit = SectionMask{1} << i;
    const bool now_on = (mask_ & bit) != 0;
    const bool allowed = op.master_on && (op.enabled & bit) != 0;
    const double lead = now_on ? leads.close(i) + params_.lookahead_off_margin_s
                               : leads.open(i) + params_.lookahead_on_margin_s;
    const double last = last_switch_t_[static_cast<std::size_t>(i)];
    // Without the rule, no division: 0 / a standing vehicle's 0 speed would be NaN.
    const double reopen = now_on || params_.reopen_min_m <= 0.0 ? 0.0 : params_.reopen_min_m / fix.speed_mps;
    const double t0 = std::max({fix.t_s + lead, t_clear, last + 1e-6, last + reopen});
    const double t1 = fix.t_s + lead + params_.horizon_s;
    if (t0 > t1) continue;
    auto desired = [&](double tau) {
      if (!allowed) return false;
      const SectionEdges e = boom_.section(i, pose(tau), fix.heading_rad);
      return wants_on(i, e.left, e.right, coverage);
    };
    const double t = first_change(desired, now_on, t0, t1, fix.speed_mps);
    const double reversal_end = last_switch_t_[static_cast<std::size_t>(i)] + params_.reversal_min_m / fix.speed_mps;
    if (std::isfinite(t) && t < reversal_end &&
        std::isfinite(first_change(desired, !now_on, t, reversal_end, fix.speed_mps)))
      continue;  // this fix only moves the last switch by a few cm: keep it
    if (std::isfinite(t)) events[static_cast<std::size_t>(ne++)] = {t, i, !now_on};
  }
  std::sort(events.begin(), events.begin() + ne, [](const Event& a, const Event& b) { return a.t < b.t; });
  if (ne > 0) {
    // Per-section leads differ, so this fix may plan a switch before one an earlier fix planned.
    // Each command carries the full-boom mask: the later one, already sent, lacks this switch and
    // would undo it at its T, and this one must not carry the later switch early. So the
    // commands from the first new switch on are (re)sent with the mask as of their own T.
    std::vector<double> times;
    for (const Switch& w : pending_)
      if (w.t > events[0].t) times.push_back(w.t);
    for (int k = 0; k < ne; ++k) {
      const Event& e = events[static_cast<std::size_t>(k)];
      const SectionMask bit = SectionMask{1} << e.section;
      mask_ = e.on ? (mask_ | bit) : (mask_ & ~bit);
      last_switch_t_[static_cast<std::size_t>(e.section)] = e.t;
      pending_.push_back({e.t, e.section, e.on});
      times.push_back(e.t);
    }
    std::stable_sort(pending_.begin(), pending_.end(), [](const Switch& a, const Switch& b) { return a.t < b.t; });
    std::sort(times.begin(), times.end());
    for (const double t : times) {
      if (!out.sections.empty() && t - out.sections.back().t_s < kSameInstantS) continue;  // one command
      out.sections.push_back({t, 0});
    }
    for (TimedSections& c : out.sections) c.mask = mask_at(c.t_s);
  }

  // Rate: the first change of the boom's rate in the hydraulic lead's window.
  const double r0 = std::max(fix.t_s + leads.rate_s, last_rate_t_ + 1e-6);
  const double r1 = fix.t_s + leads.rate_s + params_.horizon_s;
  if (r0 <= r1) {
    auto rate_at = [&](double tau) { return rate_for(pose(tau), fix.heading_rad); };
    const double first = rate_at(r0);
    if (rate_ < 0.0 && first > 0.0) {
      rate_ = first;
      last_rate_t_ = r0;
      out.rates.push_back({r0, first});
    } else if (rate_ > 0.0) {
      const double cur = rate_;
      // A rate of -1 (no section over sprayable ground) keeps the current rate.
      auto changed = [&](double tau) {
        const double r = rate_at(tau);
        return r > 0.0 && std::abs(r - cur) > 1e-9;
      };
      const double t = first_change(changed, false, r0, r1, fix.speed_mps);
      if (std::isfinite(t)) {
        rate_ = rate_at(t);
        last_rate_t_ = t;
        out.rates.push_back({t, rate_});
      }
    }
  }
  return out;
}

void paint_coverage(CoverageMap& map, const BoomFootprint& boom, Vec2 antenna0, double heading0,
                    Vec2 antenna1, double heading1, SectionMask open, double max_step_m) {
  if (open == 0 || norm(antenna1 - antenna0) > max_step_m) return;
  std::array<Vec2, kMaxSections + 1> e0{}, e1{};
  boom.edges(antenna0, heading0, e0);
  boom.edges(antenna1, heading1, e1);
  for (int i = 0; i < boom.sections(); ++i)
    if ((open >> i) & 1u)
      map.paint_quad(e0[static_cast<std::size_t>(i)], e0[static_cast<std::size_t>(i) + 1],
                     e1[static_cast<std::size_t>(i)], e1[static_cast<std::size_t>(i) + 1]);
}

}  // namespace spray::field
