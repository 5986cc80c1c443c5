#include "spray/sim/boom.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::sim {

void validate_boom(const BoomLayout& boom, std::string_view who) {
  const std::string w(who);
  if (boom.nozzles_per_section.empty() ||
      boom.nozzles_per_section.size() > static_cast<std::size_t>(kMaxSections)) {
    throw std::invalid_argument(w + ".boom.nozzles_per_section: needs 1 to " + std::to_string(kMaxSections) + " sections");
  }
  for (int n : boom.nozzles_per_section) {
    if (n < 0) throw std::invalid_argument(w + ".boom.nozzles_per_section: negative nozzle count");
  }
  if (total_nozzles(boom) == 0) {
    throw std::invalid_argument(w + ".boom.nozzles_per_section: no nozzles at all");
  }
  if (!(boom.nozzle_q_ref_lpm > 0.0) || !std::isfinite(boom.nozzle_q_ref_lpm)) {
    throw std::invalid_argument(w + ".boom.nozzle_q_ref_lpm must be positive");
  }
  if (!(boom.nozzle_p_ref_bar > 0.0) || !std::isfinite(boom.nozzle_p_ref_bar)) {
    throw std::invalid_argument(w + ".boom.nozzle_p_ref_bar must be positive");
  }
  if (!(boom.nozzle_spacing_m > 0.0) || !std::isfinite(boom.nozzle_spacing_m)) {
    throw std::invalid_argument(w + ".boom.nozzle_spacing_m must be positive");
  }
  if (!(boom.section_switch_s >= 0.0) || !std::isfinite(boom.section_switch_s)) {
    throw std::invalid_argument(w + ".boom.section_switch_s must be finite and >= 0");
  }
  const auto times_ok = [&](const std::vector<double>& t, const char* name) {
    if (!t.empty() && t.size() != boom.nozzles_per_section.size())
      throw std::invalid_argument(w + ".boom." + name + ": needs one time per section");
    for (double x : t)
      if (!(x >= 0.0) || !std::isfinite(x)) throw std::invalid_argument(w + ".boom." + name + " must be finite and >= 0");
  };
  times_ok(boom.section_open_s, "section_open_s");
  times_ok(boom.section_close_s, "section_close_s");
  if (!(boom.section_dead_time_s >= 0.0) || !std::isfinite(boom.section_dead_time_s))
    throw std::invalid_argument(w + ".boom.section_dead_time_s must be finite and >= 0");
  if (!(boom.section_drift_factor > 0.0) || !std::isfinite(boom.section_drift_factor))
    throw std::invalid_argument(w + ".boom.section_drift_factor must be > 0");
  if (!(boom.section_drift_over_s >= 0.0) || !std::isfinite(boom.section_drift_over_s))
    throw std::invalid_argument(w + ".boom.section_drift_over_s must be finite and >= 0");
}

int total_nozzles(const BoomLayout& boom) noexcept {
  int n = 0;
  for (int k : boom.nozzles_per_section) n += k;
  return n;
}

int open_nozzles(const BoomLayout& boom, SectionMask open) noexcept {
  int n = 0;
  const std::size_t count = boom.nozzles_per_section.size();
  for (std::size_t i = 0; i < count && i < static_cast<std::size_t>(kMaxSections); ++i) {
    if ((open >> i) & 1U) n += boom.nozzles_per_section[i];
  }
  return n;
}

double nozzle_flow_lpm(const BoomLayout& boom, double p_bar) noexcept {
  if (!(p_bar > 0.0) || !std::isfinite(p_bar)) return 0.0;
  return boom.nozzle_q_ref_lpm * std::sqrt(p_bar / boom.nozzle_p_ref_bar);
}

void spread_section_times(BoomLayout& boom, double mean_s, double spread_frac, double open_factor,
                          std::uint64_t seed) {
  std::uint64_t state = seed;
  const auto uniform = [&state] {  // splitmix64: the same draws on every platform
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  const std::size_t n = boom.nozzles_per_section.size();
  boom.section_open_s.assign(n, 0.0);
  boom.section_close_s.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    boom.section_close_s[i] = std::max(0.0, mean_s * (1.0 + spread_frac * (2.0 * uniform() - 1.0)));
    boom.section_open_s[i] =
        std::max(0.0, open_factor * mean_s * (1.0 + spread_frac * (2.0 * uniform() - 1.0)));
  }
}

SectionMask all_sections_mask(int count) noexcept {
  if (count <= 0) return 0;
  if (count >= kMaxSections) return kAllSections;
  return (SectionMask{1} << count) - 1U;
}

}  // namespace spray::sim
