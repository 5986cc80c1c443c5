#include "spray/sim/section_valves.hpp"

#include <algorithm>
#include <cmath>

namespace spray::sim {

SectionValveBank::SectionValveBank(const BoomLayout& boom) noexcept
    : count_(static_cast<int>(std::min<std::size_t>(boom.nozzles_per_section.size(), kMaxSections))),
      switch_s_(std::isfinite(boom.section_switch_s) ? std::max(0.0, boom.section_switch_s) : 0.0) {
  for (int i = 0; i < count_; ++i) {
    nozzles_[static_cast<std::size_t>(i)] = boom.nozzles_per_section[static_cast<std::size_t>(i)];
    fraction_[static_cast<std::size_t>(i)] = 1.0;
  }
  commanded_ = feedback_ = all_sections_mask(count_);
  update();
}

void SectionValveBank::command(SectionMask open) noexcept {
  commanded_ = open & all_sections_mask(count_);
  if (switch_s_ <= 0.0) {
    for (int i = 0; i < count_; ++i) fraction_[static_cast<std::size_t>(i)] = ((commanded_ >> i) & 1U) ? 1.0 : 0.0;
  }
  update();
}

void SectionValveBank::step(double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s) || switch_s_ <= 0.0) return;
  const double d = dt_s / switch_s_;
  for (int i = 0; i < count_; ++i) {
    double& f = fraction_[static_cast<std::size_t>(i)];
    f = ((commanded_ >> i) & 1U) ? f + d : f - d;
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
