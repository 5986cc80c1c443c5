#include "spray/sim/boom.hpp"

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

SectionMask all_sections_mask(int count) noexcept {
  if (count <= 0) return 0;
  if (count >= kMaxSections) return kAllSections;
  return (SectionMask{1} << count) - 1U;
}

}  // namespace spray::sim
