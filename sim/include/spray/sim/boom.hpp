#pragma once
// The boom as the plants see it: nozzles grouped in sections, one nozzle size, one spacing.
// Nozzle law q = q_ref·√(p/p_ref) (rigs.md "Nozzles and the set point", ISO 10625 sizes).
// Plain data plus pure functions; the sim's own copy (it never shares code with the controller).
#include <cstdint>
#include <string_view>
#include <vector>

namespace spray::sim {

// Bit i set = section i open; 64, as many as the section mask frame carries.
using SectionMask = std::uint64_t;
inline constexpr int kMaxSections = 64;
inline constexpr SectionMask kAllSections = ~SectionMask{0};

struct BoomLayout {
  std::vector<int> nozzles_per_section{3, 3, 3, 3};  // rigs.md: 12 nozzles in 4 sections (assumption)
  double nozzle_q_ref_lpm = 1.2;                     // ISO 03 at p_ref (ISO 10625, rigs.md)
  double nozzle_p_ref_bar = 3.0;                     // ISO 10625 reference pressure
  double nozzle_spacing_m = 0.5;                     // rigs.md assumption
  // Seconds from a section command to fully open or closed, the open fraction ramping linearly
  // (rigs.md "Section valves and the pressure jump"); 0 = instant, the worst case and the default.
  double section_switch_s = 0.0;
  // Section valves as they are ([sim.section_valves]): each section's own time to open and to
  // close (empty: section_switch_s for every section), a dead time from the command to the start
  // of the ramp, and a drift (wear): every time grows linearly to drift_factor × at drift_over_s.
  std::vector<double> section_open_s{}, section_close_s{};
  double section_dead_time_s = 0.0;
  double section_drift_factor = 1.0;
  double section_drift_over_s = 0.0;  // 0: no drift
};

// Per-section times drawn around mean_s: uniform within ±spread_frac, independently per section
// and direction, opening open_factor × slower; deterministic for a seed (splitmix64).
void spread_section_times(BoomLayout& boom, double mean_s, double spread_frac, double open_factor,
                          std::uint64_t seed);

// Throws std::invalid_argument("<who>.<field>: ...") on an empty/oversized/non-positive layout.
void validate_boom(const BoomLayout& boom, std::string_view who);
int total_nozzles(const BoomLayout& boom) noexcept;
int open_nozzles(const BoomLayout& boom, SectionMask open) noexcept;
// One nozzle's flow at pressure p; 0 for p ≤ 0 or non-finite p.
double nozzle_flow_lpm(const BoomLayout& boom, double p_bar) noexcept;
// Mask with the low `count` bits set.
SectionMask all_sections_mask(int count) noexcept;

}  // namespace spray::sim
