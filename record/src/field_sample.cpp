#include "spray/record/field_sample.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace spray::record {

BoomGeometry boom_from_edges(const std::vector<double>& edges_right_m, double antenna_lateral_m,
                             const std::vector<int>& nozzles_per_section, const control::NozzleModel& nozzle) {
  BoomGeometry b;
  b.nozzle = nozzle;
  for (std::size_t i = 0; i + 1 < edges_right_m.size(); ++i) {
    const double l = edges_right_m[i], r = edges_right_m[i + 1];
    const int n = i < nozzles_per_section.size() ? nozzles_per_section[i] : 1;
    // The record's lateral is + left of the boom centre.
    b.sections.push_back({-((l + r) / 2.0 - antenna_lateral_m), r - l, n});
  }
  return b;
}

AsAppliedSample measured_sample(const MeasuredFix& m) noexcept {
  AsAppliedSample s;
  s.t_s = m.t_s;
  s.x = m.boom_centre.x;
  s.y = m.boom_centre.y;
  s.heading_rad = std::numbers::pi / 2.0 - m.heading_cw_rad;  // clockwise from north -> CCW from +x
  s.speed_mps = m.speed_mps;
  s.pressure_bar = m.pressure_bar;
  s.target_rate_lpha = m.target_rate_lpha;
  s.fix_quality = m.fix_quality;
  s.section_open = m.section_feedback;
  return s;
}

std::vector<CellRow> cell_rows(const std::vector<Polygon>& projected, Point origin, double cell_m) {
  std::vector<CellRow> rows;
  std::vector<double> xs;
  for (const auto& poly : projected) {
    std::vector<const std::vector<Point>*> rings{&poly.outer};
    for (const auto& h : poly.holes) rings.push_back(&h);
    double y0 = 1e300, y1 = -1e300;
    for (const auto& p : poly.outer) y0 = std::min(y0, p.y - origin.y), y1 = std::max(y1, p.y - origin.y);
    for (int row = static_cast<int>(std::floor(y0 / cell_m - 0.5)); (row + 0.5) * cell_m <= y1; ++row) {
      const double y = (row + 0.5) * cell_m;
      xs.clear();
      for (const auto* ring : rings)
        for (std::size_t k = 0; k + 1 < ring->size(); ++k) {
          const double ay = (*ring)[k].y - origin.y, by = (*ring)[k + 1].y - origin.y;
          if ((ay <= y) == (by <= y)) continue;
          const double ax = (*ring)[k].x - origin.x, bx = (*ring)[k + 1].x - origin.x;
          xs.push_back(ax + (y - ay) / (by - ay) * (bx - ax));
        }
      std::sort(xs.begin(), xs.end());
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) rows.push_back({y, xs[k], xs[k + 1]});
    }
  }
  return rows;
}

}  // namespace spray::record
