#include "spray/control/section_timing_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spray::control {
namespace {

bool bit(SectionBits m, int i) noexcept { return ((m >> i) & 1U) != 0U; }

}  // namespace

SectionTimingEstimator::SectionTimingEstimator(const SectionTimingParams& p, int sections)
    : p_(p), count_(std::clamp(sections, 0, kMaxTimedSections)) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("section_valves.") + what);
  };
  const auto finite_ge0 = [](double x) { return std::isfinite(x) && x >= 0.0; };
  require(sections >= 1 && sections <= kMaxTimedSections, "needs 1 to 64 sections");
  require(std::isfinite(p.told_total_s) && p.told_total_s <= 10.0, "told time must be <= 10 s");
  for (int i = 0; i < kMaxTimedSections; ++i)
    require(std::isfinite(p.told_open_s[static_cast<std::size_t>(i)]) && p.told_open_s[static_cast<std::size_t>(i)] <= 10.0 &&
                std::isfinite(p.told_close_s[static_cast<std::size_t>(i)]) && p.told_close_s[static_cast<std::size_t>(i)] <= 10.0,
            "open_s and close_s must be <= 10 s");
  require(std::isfinite(p.told_dead_s) && p.told_dead_s <= 5.0, "told dead time must be <= 5 s");
  for (std::size_t i = 0; i < p.told_open_dead_s.size(); ++i)
    require(std::isfinite(p.told_open_dead_s[i]) && p.told_open_dead_s[i] <= 5.0 &&
                std::isfinite(p.told_close_dead_s[i]) && p.told_close_dead_s[i] <= 5.0,
            "open_dead_s and close_dead_s must be <= 5 s");
  require(std::isfinite(p.prior_max_s) && p.prior_max_s > 0.0 && p.prior_max_s <= 10.0,
          "prior_max_s must be in (0, 10]");
  require(finite_ge0(p.dead_max_s), "dead_max_s must be >= 0");
  require(finite_ge0(p.feedback_period_s), "feedback_period_ms must be >= 0");
  require(finite_ge0(p.margin_frac) && finite_ge0(p.margin_s), "margin must be >= 0");
  require(std::isfinite(p.blend) && p.blend > 0.0 && p.blend <= 1.0, "blend must be in (0, 1]");
  require(finite_ge0(p.mismatch_deadline_s) && finite_ge0(p.mismatch_margin_frac) &&
              finite_ge0(p.mismatch_margin_s),
          "mismatch deadline and margins must be >= 0");
  require(finite_ge0(p.slow_bound_s) && finite_ge0(p.slow_share) && finite_ge0(p.slow_min_s),
          "slow_bound_s, slow_share and slow_min_s must be >= 0");
  const bool told = p.told_total_s >= 0.0;
  // A told switching time without a told dead time is the config's ramp from the command on.
  if (told && p_.told_dead_s < 0.0) p_.told_dead_s = 0.0;
  for (std::size_t k = 0; k < timing_.size(); ++k) {
    ValveTiming& v = timing_[k];
    const double dead = told_dead_s(static_cast<int>(k / 2), k % 2 == 1);
    const double each = (k % 2 == 1 ? p.told_open_s : p.told_close_s)[k / 2];
    if (each >= 0.0) {
      v.total_s = v.told_s = each;  // told for this valve: trusted until measured
      v.confirms_told = true;
    } else if (told) {
      v.total_s = p.told_total_s + std::max(dead, 0.0);  // trusted until measured
      v.uncertainty_s = 0.0;
      v.told_s = v.total_s;
      v.confirms_told = true;
    } else {
      v.total_s = v.uncertainty_s = 0.5 * p.prior_max_s;  // anything in [0, prior_max]
    }
    v.dead_s = dead >= 0.0 ? dead : 0.5 * std::min(p_.dead_max_s, v.total_s);
  }
}

double SectionTimingEstimator::told_dead_s(int section, bool opening) const noexcept {
  const auto i = static_cast<std::size_t>(std::clamp(section, 0, kMaxTimedSections - 1));
  const double each = (opening ? p_.told_open_dead_s : p_.told_close_dead_s)[i];
  return each >= 0.0 ? each : p_.told_dead_s;
}

const ValveTiming& SectionTimingEstimator::timing(int section, bool opening) const noexcept {
  const int s = std::clamp(section, 0, kMaxTimedSections - 1);
  return timing_[static_cast<std::size_t>(2 * s + (opening ? 1 : 0))];
}

void SectionTimingEstimator::measure(int section, bool opening, double sample, double t) noexcept {
  ValveTiming& v = at(section, opening);
  // Innovation against the prediction for now: the level moved on by the rate.
  const double pred = v.switches > 0 ? v.level_s + v.rate_per_s * (t - v.last_t_s) : v.total_s;
  const double e = sample - pred;
  ++v.switches;
  if (v.switches == 1) {
    v.total_s = v.level_s = sample;
    v.rate_per_s = 0.0;
    v.first_total_s = sample;
    // One sample: caution until the next ones agree (at most two frames of scatter: a first
    // sample is no worse than the grid), unless it agrees with the told time.
    const bool each = (opening ? p_.told_open_s : p_.told_close_s)[static_cast<std::size_t>(section)] >= 0.0;
    const double told = each ? v.told_s : p_.told_total_s;
    v.spread_s = std::min(0.1 * sample, told >= 0.0 ? std::fabs(sample - told) : 2.0 * p_.feedback_period_s);
  } else {
    const double w = std::max(1.0 / v.switches, p_.blend);
    // Level and rate (a two-state, Holt-type estimate in run time). A change between successive
    // samples within the frame grid's ±1.5 periods is no evidence of wear: the rate stays put.
    const double dt = t - v.last_t_s;
    const double step = sample - v.last_sample_s;
    const double rate_before = v.rate_per_s;
    const double observed = dt > 0.0 && std::fabs(step) > 1.5 * p_.feedback_period_s ? step / dt : 0.0;
    // A valve seen wearing is followed closer: the level leans on the newest sample.
    v.level_s = pred + (observed != 0.0 ? std::max(w, kWearBlend) : w) * e;
    v.rate_per_s = v.switches == 2 ? observed : v.rate_per_s + w * (observed - v.rate_per_s);
    // At most kMaxWearPerS of the level per second either way.
    const double cap = kMaxWearPerS * v.level_s;
    v.rate_per_s = std::clamp(v.rate_per_s, -cap, cap);
    v.total_s = v.level_s;
    // The scatter is what the rate does not explain.
    const double unexplained = sample - (pred - rate_before * dt + v.rate_per_s * dt);
    v.spread_s += w * (std::fabs(unexplained) - v.spread_s);
  }
  // Set-membership on the frame grid: the edge comes within one period after the valve's end.
  const double edge_lo = sample - 0.5 * p_.feedback_period_s;
  const bool steady = v.switches >= 2 && v.rate_per_s == 0.0;
  v.grid_lo_s = steady ? std::max(v.grid_lo_s, edge_lo) : edge_lo;
  v.last_t_s = t;
  v.last_sample_s = sample;
  v.uncertainty_s = base_uncertainty(v);
  v.lo_floor_s = steady ? v.grid_lo_s - (v.uncertainty_s - 0.5 * p_.feedback_period_s) : 0.0;
  if (told_dead_s(section, opening) < 0.0 && (v.dead_early_n == 0 || v.dead_late_n == 0)) v.dead_s = 0.5 * std::min(p_.dead_max_s, v.total_s);
  v.confirms_told = v.told_s >= 0.0 && std::fabs(v.total_s - v.told_s) <=
                                           0.5 * p_.feedback_period_s + std::max(p_.margin_frac * v.told_s, p_.margin_s);
}

double SectionTimingEstimator::base_uncertainty(const ValveTiming& v) const noexcept {
  // The frame grid alone scatters samples by a mean |difference| of a third of the period: only
  // the scatter beyond it widens the range.
  const double scatter = std::max(0.0, v.spread_s - p_.feedback_period_s / 3.0);
  return 0.5 * p_.feedback_period_s + std::max(p_.margin_frac * v.total_s, p_.margin_s) + 2.0 * scatter;
}

double SectionTimingEstimator::deadline_s(int section, bool opening) const noexcept {
  const ValveTiming& v = timing(section, opening);
  const double travel = v.hi() * (1.0 + p_.mismatch_margin_frac) + p_.mismatch_margin_s +
                        p_.feedback_period_s;
  // Unmeasured: never shorter than the configured deadline; measured: the valve's own.
  return v.switches > 0 ? travel : std::max(travel, p_.mismatch_deadline_s);
}

void SectionTimingEstimator::observe(double t, SectionBits cmd, SectionBits fb) noexcept {
  command(t, cmd, fb);
  feedback(t, fb);
}

void SectionTimingEstimator::command(double t, SectionBits cmd, SectionBits fb) noexcept {
  if (!std::isfinite(t)) return;
  if (!started_) {
    last_cmd_ = cmd;
    started_ = true;
  }
  const SectionBits edges = cmd ^ last_cmd_;
  last_cmd_ = cmd;
  if (edges != 0) {
    // A new change: fit its onset if it moves every changed valve one way from its end.
    const bool opening = (edges & cmd) == edges;
    const bool one_way = opening || (edges & cmd) == 0;
    const bool from_end = ((fb ^ cmd) & edges) == edges;
    onset_mask_ = one_way && from_end ? edges : 0;
    onset_opening_ = opening;
    fit_early_ = fit_late_ = LineFit{};
    onset_min_total_s_ = p_.prior_max_s;
    for (int i = 0; i < count_; ++i)
      if (bit(onset_mask_, i) && timing(i, opening).switches > 0)
        onset_min_total_s_ = std::min(onset_min_total_s_, timing(i, opening).total_s);
  }
  for (int i = 0; i < count_; ++i) {
    const SectionBits b = SectionBits{1} << i;
    if (!(edges & b)) continue;
    const auto k = static_cast<std::size_t>(i);
    commanded_at_[k] = t;
    // At its end already (a reversal before the end was reached): nothing to measure.
    if (bit(fb, i) != bit(cmd, i)) {
      pending_ |= b;
      mismatch_ |= b;
      travelling_ |= b;
      mismatch_since_[k] = t;
    } else {
      pending_ &= ~b;
      mismatch_ &= ~b;
      travelling_ &= ~b;
    }
  }
}

void SectionTimingEstimator::feedback(double t, SectionBits fb) noexcept {
  if (!std::isfinite(t) || !started_) return;
  overdue_ = 0;
  for (int i = 0; i < count_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const SectionBits b = SectionBits{1} << i;
    const bool want_open = bit(last_cmd_, i);
    if (bit(fb, i) == want_open) {
      if (pending_ & b) {
        const double sample = std::max(0.0, t - commanded_at_[k] - 0.5 * p_.feedback_period_s);
        measure(i, want_open, sample, t);
      }
      pending_ &= ~b;
      mismatch_ &= ~b;
      travelling_ &= ~b;
      continue;
    }
    if (!(mismatch_ & b)) {  // a valve that left its end by itself
      mismatch_ |= b;
      travelling_ &= ~b;
      mismatch_since_[k] = t;
    }
    const double deadline = (travelling_ & b) ? deadline_s(i, want_open) : p_.mismatch_deadline_s;
    if (t - mismatch_since_[k] >= deadline) overdue_ |= b;
  }
  // A wearing valve's estimate moves with the run time; its range widens by a quarter of the way.
  for (int i = 0; i < count_; ++i)
    for (const bool opening : {false, true}) {
      ValveTiming& v = at(i, opening);
      if (v.switches < 2 || v.rate_per_s == 0.0) continue;
      const double moved = v.rate_per_s * std::max(0.0, t - v.last_t_s);
      v.total_s = std::max(0.0, v.level_s + moved);
      v.uncertainty_s = base_uncertainty(v) + 0.25 * std::fabs(moved);
      v.lo_floor_s = 0.0;  // a wearing valve is not steady
    }
  // Warnings, from the measured valves.
  slowed_ = short_ = 0;
  for (int i = 0; i < count_; ++i) {
    for (const bool opening : {false, true}) {
      const ValveTiming& v = timing(i, opening);
      if (v.switches == 0) continue;
      const SectionBits b = SectionBits{1} << i;
      if (v.total_s > p_.mismatch_deadline_s) short_ |= b;
      const bool over_bound = p_.slow_bound_s > 0.0 && v.total_s > p_.slow_bound_s;
      const bool slowed = v.switches >= 2 &&
                          v.total_s > v.first_total_s * (1.0 + p_.slow_share) &&
                          v.total_s - v.first_total_s >= p_.slow_min_s;
      if (over_bound || slowed) slowed_ |= b;
    }
  }
}

void SectionTimingEstimator::LineFit::add(double x, double y) noexcept {
  ++n;
  s += x;
  f += y;
  ss += x * x;
  sf += x * y;
  ff += y * y;
}

bool SectionTimingEstimator::LineFit::onset(double& at_s) const noexcept {
  if (n < kOnsetMinPoints) return false;
  const double nd = static_cast<double>(n);
  const double den = nd * ss - s * s;
  if (!(den > 0.0)) return false;
  const double b = (nd * sf - s * f) / den;  // share per second
  const double a = (f - b * s) / nd;
  if (!(b > 0.0)) return false;
  // Mean squared residual of the line, from the sums.
  const double sse = ff - 2.0 * a * f - 2.0 * b * sf + nd * a * a + 2.0 * a * b * s + b * b * ss;
  if (!(std::sqrt(std::max(0.0, sse) / nd) <= kOnsetMaxRms)) return false;
  at_s = -a / b;
  return std::isfinite(at_s);
}

void SectionTimingEstimator::pressure_onset(double since, double frac_early, double frac_late) noexcept {
  if (onset_mask_ == 0 || !(since > 0.0) || !std::isfinite(frac_early) || !std::isfinite(frac_late)) return;
  // No onset by the fastest valve's end (and some): nothing to learn from this change.
  if (since > onset_min_total_s_ + 0.5) {
    onset_mask_ = 0;
    return;
  }
  const auto feed = [&](LineFit& fit, double y) {
    if (fit.done) return;
    if (y < kOnsetLo) {
      fit = LineFit{};  // back below the window (noise crossed it): start over
    } else if (y <= kOnsetHi) {
      fit.add(since, y);
      fit.above = 0;
    } else if (++fit.above >= kOnsetConfirm) {
      fit.done = true;
    }
  };
  feed(fit_early_, frac_early);
  feed(fit_late_, frac_late);
  if (!fit_early_.done || !fit_late_.done) return;
  // Each end on its own: the early fit bounds the onset from below, the late one from above. An
  // onset well before the command or after the fastest valve reached its end is not one.
  double early = 0.0, late = 0.0;
  const bool early_ok = fit_early_.onset(early) && early > -0.05 && early <= onset_min_total_s_;
  const bool late_ok = fit_late_.onset(late) && late > -0.05 && late <= onset_min_total_s_;
  learn_dead(early_ok, std::max(0.0, early), late_ok, std::max(0.0, late));
  onset_mask_ = 0;
}

void SectionTimingEstimator::learn_dead(bool early_ok, double early, bool late_ok, double late) noexcept {
  if (!early_ok && !late_ok) return;
  int moved = 0;
  for (int i = 0; i < count_; ++i) moved += bit(onset_mask_, i) ? 1 : 0;
  const auto blend = [&](int& n, double& x, double sample) {
    ++n;
    const double w = std::max(1.0 / n, p_.blend);
    const double e = n == 1 ? 0.0 : sample - x;
    x = n == 1 ? sample : x + w * e;
    return std::pair{w, std::fabs(e)};
  };
  for (int i = 0; i < count_; ++i) {
    if (!bit(onset_mask_, i)) continue;
    ValveTiming& v = at(i, onset_opening_);
    ++v.dead_switches;
    v.dead_solo = v.dead_solo && moved == 1;
    if (early_ok) {
      const auto [w, e] = blend(v.dead_early_n, v.dead_early_s, early);
      v.dead_spread_s += w * (e - v.dead_spread_s);
    }
    if (late_ok) {
      const auto [w, e] = blend(v.dead_late_n, v.dead_late_s, late);
      v.dead_spread_s += w * (e - v.dead_spread_s);
    }
    const bool both = v.dead_early_n > 0 && v.dead_late_n > 0;
    v.dead_unc_s = both ? 0.5 * std::fabs(v.dead_late_s - v.dead_early_s) + p_.margin_s + 2.0 * v.dead_spread_s : 0.0;
    if (told_dead_s(i, onset_opening_) < 0.0 && both)
      v.dead_s = std::min(0.5 * (v.dead_early_s + v.dead_late_s), v.total_s);
  }
}

double SectionTimingEstimator::dead_lo_s(int section, bool opening) const noexcept {
  const ValveTiming& v = timing(section, opening);
  if (told_dead_s(section, opening) >= 0.0) return v.dead_s;
  if (v.dead_early_n < kDeadLearnAfter) return 0.0;
  const double lo = v.dead_early_s - p_.margin_s - 2.0 * v.dead_spread_s;
  return std::clamp(lo, 0.0, v.lo());
}

double SectionTimingEstimator::dead_hi_s(int section, bool opening) const noexcept {
  const ValveTiming& v = timing(section, opening);
  if (told_dead_s(section, opening) >= 0.0) return v.dead_s;
  double hi = std::min(p_.dead_max_s, v.hi());
  if (v.dead_late_n >= kDeadLearnAfter && v.dead_solo)
    hi = std::min(v.hi(), v.dead_late_s + p_.margin_s + 2.0 * v.dead_spread_s);
  return std::max(hi, dead_lo_s(section, opening));
}

SectionRampBounds SectionTimingEstimator::bounds(SectionBits changed, bool opening) const noexcept {
  SectionRampBounds r{};
  bool any = false;
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < count_; ++i) {
    if (!bit(changed, i)) continue;
    const ValveTiming& v = timing(i, opening);
    sum += v.confirms_told ? v.told_s : v.total_s;
    ++n;
    const double d_lo = dead_lo_s(i, opening);
    const double d_hi = dead_hi_s(i, opening);
    if (!any) {
      r = {v.lo(), v.hi(), 0.0, d_lo, d_hi};
      any = true;
      continue;
    }
    r.total_lo_s = std::min(r.total_lo_s, v.lo());
    r.total_hi_s = std::max(r.total_hi_s, v.hi());
    r.dead_lo_s = std::min(r.dead_lo_s, d_lo);
    r.dead_hi_s = std::max(r.dead_hi_s, d_hi);
  }
  r.total_s = n > 0 ? sum / n : 0.0;
  return r;
}

double SectionTimingEstimator::half_travel_s(int section, bool opening) const noexcept {
  const ValveTiming& v = timing(section, opening);
  return std::min(v.dead_s, v.total_s) + 0.5 * v.switch_s();
}

}  // namespace spray::control
