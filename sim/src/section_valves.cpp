#include "spray/sim/section_valves.hpp"

#include <algorithm>
#include <cmath>

namespace spray::sim {
namespace {

double non_negative(double x) noexcept { return std::isfinite(x) ? std::max(0.0, x) : 0.0; }

}  // namespace

SectionValveBank::SectionValveBank(const BoomLayout& boom) noexcept
    : count_(static_cast<int>(std::min<std::size_t>(boom.nozzles_per_section.size(), kMaxSections))),
      dead_s_(non_negative(boom.section_dead_time_s)),
      drift_factor_(std::isfinite(boom.section_drift_factor) && boom.section_drift_factor > 0.0
                        ? boom.section_drift_factor
                        : 1.0),
      drift_over_s_(non_negative(boom.section_drift_over_s)) {
  const double common = non_negative(boom.section_switch_s);
  for (int i = 0; i < count_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    nozzles_[k] = boom.nozzles_per_section[k];
    fraction_[k] = 1.0;
    open_s_[k] = k < boom.section_open_s.size() ? non_negative(boom.section_open_s[k]) : common;
    close_s_[k] = k < boom.section_close_s.size() ? non_negative(boom.section_close_s[k]) : common;
    commanded_at_s_[k] = -1e9;
  }
  commanded_ = feedback_ = all_sections_mask(count_);
  update();
}

double SectionValveBank::drift() const noexcept {
  if (!(drift_over_s_ > 0.0)) return 1.0;
  return 1.0 + (drift_factor_ - 1.0) * std::min(t_s_ / drift_over_s_, 1.0);
}

double SectionValveBank::switch_time_s(int section, bool opening) const noexcept {
  if (section < 0 || section >= count_) return 0.0;
  const auto k = static_cast<std::size_t>(section);
  return (opening ? open_s_[k] : close_s_[k]) * drift();
}

void SectionValveBank::command(SectionMask open) noexcept {
  const SectionMask next = open & all_sections_mask(count_);
  const SectionMask changed = next ^ commanded_;
  commanded_ = next;
  for (int i = 0; i < count_; ++i) {
    if (!((changed >> i) & 1U)) continue;
    const auto k = static_cast<std::size_t>(i);
    commanded_at_s_[k] = t_s_;
    const bool opening = (commanded_ >> i) & 1U;
    if (dead_s_ <= 0.0 && switch_time_s(i, opening) <= 0.0) fraction_[k] = opening ? 1.0 : 0.0;
  }
  update();
}

void SectionValveBank::step(double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  t_s_ += dt_s;
  for (int i = 0; i < count_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // The part of this step after the dead time (the ramp starts dead_s after the command).
    const double moving_s = std::min(dt_s, t_s_ - (commanded_at_s_[k] + dead_s_));
    if (!(moving_s > 0.0)) continue;
    const bool opening = (commanded_ >> i) & 1U;
    double& f = fraction_[k];
    if (f == (opening ? 1.0 : 0.0)) continue;
    const double T = switch_time_s(i, opening);
    const double d = T > 0.0 ? moving_s / T : 1.0;
    f = opening ? f + d : f - d;
    // Snap to the ends, so that rounding in the sum of steps cannot leave a valve 1e-16 short.
    constexpr double kEnd = 1e-9;
    f = f >= 1.0 - kEnd ? 1.0 : f <= kEnd ? 0.0 : f;
  }
  update();
}

void SectionValveBank::update() noexcept {
  n_eff_ = 0.0;
  for (int i = 0; i < count_; ++i) {
    const double f = fraction_[static_cast<std::size_t>(i)];
    n_eff_ += f * nozzles_[static_cast<std::size_t>(i)];
    const SectionMask bit = SectionMask{1} << i;
    if (f >= 1.0) feedback_ |= bit;
    if (f <= 0.0) feedback_ &= ~bit;  // in between: the last end reached
  }
}

SectionMask SectionValveBank::fully_open() const noexcept {
  SectionMask m = 0;
  for (int i = 0; i < count_; ++i)
    if (fraction_[static_cast<std::size_t>(i)] >= 1.0) m |= SectionMask{1} << i;
  return m;
}

double SectionValveBank::open_fraction(int section) const noexcept {
  return section >= 0 && section < count_ ? fraction_[static_cast<std::size_t>(section)] : 0.0;
}

int SectionValveBank::nozzles_not_closed() const noexcept {
  int n = 0;
  for (int i = 0; i < count_; ++i)
    if (fraction_[static_cast<std::size_t>(i)] > 0.0) n += nozzles_[static_cast<std::size_t>(i)];
  return n;
}

}  // namespace spray::sim
