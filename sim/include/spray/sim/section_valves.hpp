#pragma once
// The boom's section valves as the plants see them (rigs.md "Section valves and the pressure
// jump"): each section's open fraction ramps linearly from its position toward the commanded
// end, in that section's own time for that direction (BoomLayout::section_open_s /
// section_close_s, else section_switch_s; 0 = instant), after an optional dead time from the
// command, and with an optional drift (the times grow over the run, a valve wearing). The
// fractions weight the nozzles in the hydraulic balance and in the applied volume. Feedback is
// what an end-position switch reports: a section reads open once fully open, closed once fully
// closed, and keeps its last reading while it travels. Fixed-size state: command() and step()
// do not allocate.
#include <array>

#include "spray/sim/boom.hpp"

namespace spray::sim {

class SectionValveBank {
 public:
  explicit SectionValveBank(const BoomLayout& boom) noexcept;  // all sections open, at rest

  // Bits beyond the boom's sections are ignored. Instant valves without dead time reach the new
  // end here.
  void command(SectionMask open) noexcept;
  // Move every travelling valve for dt_s toward its commanded end (non-positive dt: no motion).
  void step(double dt_s) noexcept;

  SectionMask commanded() const noexcept { return commanded_; }
  SectionMask feedback() const noexcept { return feedback_; }
  SectionMask fully_open() const noexcept;
  double open_fraction(int section) const noexcept;
  // Σ open fraction × nozzles of the section.
  double effective_nozzles() const noexcept { return n_eff_; }
  // Nozzles of the sections that are not fully closed.
  int nozzles_not_closed() const noexcept;
  int section_count() const noexcept { return count_; }
  // The time section i takes now to open (or close), drift included (for reports and tests).
  double switch_time_s(int section, bool opening) const noexcept;

 private:
  void update() noexcept;
  double drift() const noexcept;

  std::array<int, kMaxSections> nozzles_{};
  std::array<double, kMaxSections> fraction_{};
  std::array<double, kMaxSections> open_s_{}, close_s_{};
  std::array<double, kMaxSections> commanded_at_s_{};  // of the section's last change
  int count_ = 0;
  double dead_s_ = 0.0;
  double drift_factor_ = 1.0, drift_over_s_ = 0.0;
  double t_s_ = 0.0;
  SectionMask commanded_ = 0;
  SectionMask feedback_ = 0;
  double n_eff_ = 0.0;
};

}  // namespace spray::sim
