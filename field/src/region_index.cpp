#include "spray/field/region_index.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::field {

RegionIndex::RegionIndex(const std::vector<Polygon>& polygons, const std::vector<int>& labels,
                         double strip_m)
    : labels_(labels), parity_(polygons.size(), 0), strip_m_(strip_m) {
  if (labels.size() != polygons.size()) throw std::invalid_argument("RegionIndex: one label per polygon");
  if (!(strip_m > 0.0)) throw std::invalid_argument("RegionIndex: strip_m must be > 0");
  for (const auto& p : polygons) {
    const Box b = bounds(p);
    if (b.empty()) continue;
    box_.add({b.min_x, b.min_y});
    box_.add({b.max_x, b.max_y});
  }
  if (box_.empty()) return;
  const auto n = static_cast<std::size_t>(std::floor((box_.max_y - box_.min_y) / strip_m_)) + 1;
  strips_.resize(n);
  auto add_ring = [&](const Ring& r, int poly) {
    for (std::size_t i = 0, m = r.size(), j = m - 1; i < m; j = i++) {
      const Vec2 a = r[j], b = r[i];
      if (a.y == b.y) continue;  // horizontal edges never cross a horizontal ray (half-open rule)
      const double lo = std::min(a.y, b.y), hi = std::max(a.y, b.y);
      const auto s0 = static_cast<std::size_t>(std::floor((lo - box_.min_y) / strip_m_));
      const auto s1 = std::min(n - 1, static_cast<std::size_t>(std::floor((hi - box_.min_y) / strip_m_)));
      for (std::size_t s = s0; s <= s1; ++s) strips_[s].push_back({a.x, a.y, b.x, b.y, poly});
    }
  };
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    add_ring(polygons[k].outer, static_cast<int>(k));
    for (const auto& h : polygons[k].holes) add_ring(h, static_cast<int>(k));
  }
  touched_.reserve(polygons.size());
}

int RegionIndex::label_at(Vec2 q) const noexcept {
  if (strips_.empty() || !(q.y >= box_.min_y && q.y <= box_.max_y && q.x >= box_.min_x && q.x <= box_.max_x))
    return -1;
  const auto s = std::min(strips_.size() - 1, static_cast<std::size_t>((q.y - box_.min_y) / strip_m_));
  touched_.clear();
  for (const Edge& e : strips_[s]) {
    if ((e.y0 > q.y) == (e.y1 > q.y)) continue;
    const double x = e.x0 + (q.y - e.y0) * (e.x1 - e.x0) / (e.y1 - e.y0);
    if (x <= q.x) continue;
    auto& p = parity_[static_cast<std::size_t>(e.poly)];
    if ((p & 2u) == 0) {  // bit 1: touched by this query; bit 0: crossing parity
      touched_.push_back(e.poly);
      p = uint8_t{2};
    }
    p = static_cast<uint8_t>(p ^ 1u);
  }
  int found = -1;
  for (int k : touched_) {
    auto& p = parity_[static_cast<std::size_t>(k)];
    if ((p & 1u) != 0 && found < 0) found = labels_[static_cast<std::size_t>(k)];
    p = 0;
  }
  return found;
}

}  // namespace spray::field
