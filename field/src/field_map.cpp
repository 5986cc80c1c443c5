#include "spray/field/field_map.hpp"

#include <numeric>

namespace spray::field {

namespace {
std::vector<int> iota_labels(std::size_t n) {
  std::vector<int> l(n);
  std::iota(l.begin(), l.end(), 0);
  return l;
}
std::vector<Polygon> shapes(const std::vector<Zone>& zones) {
  std::vector<Polygon> s;
  s.reserve(zones.size());
  for (const auto& z : zones) s.push_back(z.shape);
  return s;
}
}  // namespace

FieldMap::FieldMap(std::vector<Polygon> boundary, std::vector<Zone> zones, double default_rate_lpha,
                   LocalFrame frame)
    : boundary_(std::move(boundary)),
      zones_(std::move(zones)),
      default_rate_lpha_(default_rate_lpha),
      frame_(std::move(frame)),
      boundary_index_(boundary_, iota_labels(boundary_.size())),
      zone_index_(shapes(zones_), iota_labels(zones_.size())) {}

double FieldMap::rate_at(Vec2 p) const noexcept {
  if (!inside(p)) return 0.0;
  const int z = zone_at(p);
  return z >= 0 ? zones_[static_cast<std::size_t>(z)].rate_lpha : default_rate_lpha_;
}

double FieldMap::area_m2() const noexcept {
  double a = 0.0;
  for (const auto& p : boundary_) a += polygon_area_m2(p);
  return a;
}

}  // namespace spray::field
