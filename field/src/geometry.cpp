#include "spray/field/geometry.hpp"

#include <algorithm>

namespace spray::field {

double ring_area_m2(const Ring& r) noexcept {
  double a = 0.0;
  for (std::size_t i = 0, n = r.size(); i < n; ++i) a += cross(r[i], r[(i + 1) % n]);
  return std::abs(a) * 0.5;
}

double polygon_area_m2(const Polygon& p) noexcept {
  double a = ring_area_m2(p.outer);
  for (const auto& h : p.holes) a -= ring_area_m2(h);
  return a;
}

static bool ring_crossings_odd(const Ring& r, Vec2 q) noexcept {
  bool odd = false;
  for (std::size_t i = 0, n = r.size(), j = n - 1; i < n; j = i++) {
    const Vec2 a = r[j], b = r[i];
    if ((a.y > q.y) != (b.y > q.y)) {
      const double x = a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (x > q.x) odd = !odd;
    }
  }
  return odd;
}

bool contains(const Polygon& p, Vec2 q) noexcept {
  bool in = ring_crossings_odd(p.outer, q);
  for (const auto& h : p.holes) in = in != ring_crossings_odd(h, q);
  return in;
}

void Box::add(Vec2 p) noexcept {
  min_x = std::min(min_x, p.x);
  min_y = std::min(min_y, p.y);
  max_x = std::max(max_x, p.x);
  max_y = std::max(max_y, p.y);
}

Box bounds(const Polygon& p) noexcept {
  Box b;
  for (const auto& v : p.outer) b.add(v);
  return b;
}

}  // namespace spray::field
