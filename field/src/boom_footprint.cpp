#include "spray/field/boom_footprint.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::field {

void validate(const BoomGeometry& g, const char* who) {
  const std::string w(who);
  if (g.section_widths_m.empty() || g.section_widths_m.size() > static_cast<std::size_t>(kMaxSections))
    throw std::invalid_argument(w + ".section_widths_m: 1 to 64 sections, got " +
                                std::to_string(g.section_widths_m.size()));
  for (std::size_t i = 0; i < g.section_widths_m.size(); ++i)
    if (!(g.section_widths_m[i] > 0.0) || !std::isfinite(g.section_widths_m[i]))
      throw std::invalid_argument(w + ".section_widths_m[" + std::to_string(i) + "]: width must be > 0 m");
  if (!std::isfinite(g.antenna_to_boom_m) || !std::isfinite(g.antenna_lateral_m))
    throw std::invalid_argument(w + ".antenna_to_boom_m / antenna_lateral_m: must be finite");
}

BoomFootprint::BoomFootprint(BoomGeometry g) : g_(std::move(g)) {
  validate(g_);
  double total = 0.0;
  for (double w : g_.section_widths_m) total += w;
  // Edges computed once, so section i's right end and section i+1's left end are the same number.
  lateral_.reserve(g_.section_widths_m.size() + 1);
  double x = g_.antenna_lateral_m - total / 2.0;
  lateral_.push_back(x);
  for (double w : g_.section_widths_m) lateral_.push_back(x += w);
}

Vec2 BoomFootprint::boom_centre(Vec2 antenna, double heading_rad) const noexcept {
  return antenna - g_.antenna_to_boom_m * heading_vector(heading_rad) +
         g_.antenna_lateral_m * right_vector(heading_rad);
}

Vec2 BoomFootprint::edge(int k, Vec2 antenna, double heading_rad) const noexcept {
  return antenna - g_.antenna_to_boom_m * heading_vector(heading_rad) +
         lateral_[static_cast<std::size_t>(k)] * right_vector(heading_rad);
}

void BoomFootprint::edges(Vec2 antenna, double heading_rad, std::span<Vec2> out) const noexcept {
  const Vec2 base = antenna - g_.antenna_to_boom_m * heading_vector(heading_rad);
  const Vec2 r = right_vector(heading_rad);
  for (std::size_t k = 0; k < lateral_.size() && k < out.size(); ++k) out[k] = base + lateral_[k] * r;
}

}  // namespace spray::field
