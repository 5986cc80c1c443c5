#include "spray/sim/rig_b_valve_map.hpp"

#include <algorithm>
#include <cmath>

namespace spray::sim {
namespace {

using Field = double RigBTableRow::*;

// Fill "—" cells of one column from the nearest defined rows above and below (000 Table 2:
// 80–100 % have none; they take the 70 % row's value, their only neighbour).
void fill_missing(std::vector<RigBTableRow>& rows, Field f) {
  const std::size_t n = rows.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(rows[i].*f)) continue;
    std::size_t lo = i, hi = i;
    bool has_lo = false, has_hi = false;
    for (std::size_t j = i; j-- > 0;) {
      if (!std::isnan(rows[j].*f)) { lo = j; has_lo = true; break; }
    }
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!std::isnan(rows[j].*f)) { hi = j; has_hi = true; break; }
    }
    if (has_lo && has_hi) {
      const double w = (rows[i].aperture_pct - rows[lo].aperture_pct) /
                       (rows[hi].aperture_pct - rows[lo].aperture_pct);
      rows[i].*f = rows[lo].*f + w * (rows[hi].*f - rows[lo].*f);
    } else {
      rows[i].*f = has_lo ? rows[lo].*f : rows[hi].*f;  // validate() guarantees one side
    }
  }
}

std::vector<RigBTableRow> prepared(std::vector<RigBTableRow> rows) {
  std::sort(rows.begin(), rows.end(),
            [](const RigBTableRow& a, const RigBTableRow& b) { return a.aperture_pct < b.aperture_pct; });
  fill_missing(rows, &RigBTableRow::delay_s);
  fill_missing(rows, &RigBTableRow::tau_s);
  return rows;
}

// Linear interpolation on rows sorted by aperture; constant beyond the ends. Allocation-free.
double interpolate(const std::vector<RigBTableRow>& rows, Field f, double a) noexcept {
  if (a <= rows.front().aperture_pct) return rows.front().*f;
  if (a >= rows.back().aperture_pct) return rows.back().*f;
  const auto it = std::upper_bound(rows.begin(), rows.end(), a, [](double v, const RigBTableRow& r) {
    return v < r.aperture_pct;
  });
  const RigBTableRow& hi = *it;
  const RigBTableRow& lo = *(it - 1);
  const double w = (a - lo.aperture_pct) / (hi.aperture_pct - lo.aperture_pct);
  return lo.*f + w * (hi.*f - lo.*f);
}

}  // namespace

RigBValveMap::RigBValveMap(const RigBParams& p)
    : opening_((validate(p), prepared(p.opening))), closing_(prepared(p.closing)) {}

double RigBValveMap::opening_bar(double a) const noexcept {
  return interpolate(opening_, &RigBTableRow::pressure_bar, a);
}

double RigBValveMap::closing_bar(double a) const noexcept {
  return interpolate(closing_, &RigBTableRow::pressure_bar, a);
}

double RigBValveMap::hysteresis_bar(double p_prev_bar, double a, bool opening) const noexcept {
  const double up = opening_bar(a);
  const double down = closing_bar(a);
  const double lo = std::min(up, down), hi = std::max(up, down);
  // Opening lowers the pressure along the opening branch, closing raises it along the closing
  // branch; in between (just after a reversal) it holds. Always inside the measured band.
  const double p = opening ? std::min(p_prev_bar, up) : std::max(p_prev_bar, down);
  return std::clamp(p, lo, hi);
}

double RigBValveMap::delay_s(double a, bool opening) const noexcept {
  return interpolate(opening ? opening_ : closing_, &RigBTableRow::delay_s, a);
}

double RigBValveMap::tau_s(double a, bool opening) const noexcept {
  return interpolate(opening ? opening_ : closing_, &RigBTableRow::tau_s, a);
}

}  // namespace spray::sim
