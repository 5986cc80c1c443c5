#include "spray/control/gain_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace spray::control {
namespace {

[[noreturn]] void fail(const char* dir, std::size_t row, const std::string& what) {
  throw std::invalid_argument("gain_schedule." + std::string(dir) + "[" + std::to_string(row) + "]: " + what);
}

std::vector<GainBand> validated_ascending(std::vector<GainBand> rows, const char* dir) {
  if (rows.empty()) throw std::invalid_argument(std::string("gain_schedule.") + dir + ": no bands");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const GainBand& b = rows[i];
    if (!std::isfinite(b.p_from_bar) || !std::isfinite(b.p_to_bar)) fail(dir, i, "band edges must be finite");
    if (b.p_from_bar == b.p_to_bar) fail(dir, i, "empty band (p_from_bar == p_to_bar)");
    if (!std::isfinite(b.gains.kp) || b.gains.kp == 0.0) fail(dir, i, "kp must be finite and non-zero");
    if (!std::isfinite(b.gains.ti_s) || b.gains.ti_s <= 0.0) fail(dir, i, "ti_s must be finite and > 0");
    if (!std::isfinite(b.gains.td_s) || b.gains.td_s < 0.0) fail(dir, i, "td_s must be finite and >= 0");
  }
  // Strictly monotonic in table order (ascending or descending, not mixed), bands not overlapping.
  if (rows.size() > 1) {
    auto lo = [](const GainBand& b) { return std::min(b.p_from_bar, b.p_to_bar); };
    auto hi = [](const GainBand& b) { return std::max(b.p_from_bar, b.p_to_bar); };
    const bool ascending = lo(rows[1]) > lo(rows[0]);
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const GainBand& a = rows[i - 1];
      const GainBand& b = rows[i];
      const bool ok = ascending ? (lo(b) >= hi(a)) : (hi(b) <= lo(a));
      if (!ok) fail(dir, i, "operating points not strictly monotonic or bands overlap (compared with the row before)");
    }
    if (!ascending) std::reverse(rows.begin(), rows.end());
  }
  for (GainBand& b : rows) {
    if (b.p_from_bar > b.p_to_bar) std::swap(b.p_from_bar, b.p_to_bar);
  }
  return rows;
}

double centre(const GainBand& b) { return 0.5 * (b.p_from_bar + b.p_to_bar); }

double lerp(double a, double b, double w) { return a + w * (b - a); }

// Index of the band for nearest-band lookup: the containing one, else the closest.
std::size_t nearest(const std::vector<GainBand>& bands, double p) {
  std::size_t best = 0;
  double best_d = INFINITY;
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const double d = p < bands[i].p_from_bar ? bands[i].p_from_bar - p : p > bands[i].p_to_bar ? p - bands[i].p_to_bar : 0.0;
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

// Calls f(i, j, w): value = lerp(row i, row j, w).
template <typename F>
auto schedule(const std::vector<GainBand>& bands, ScheduleLookup lookup, double p, F f) {
  if (!std::isfinite(p)) return f(0, 0, 0.0);
  if (lookup == ScheduleLookup::NearestBand || bands.size() == 1) {
    const std::size_t i = nearest(bands, p);
    return f(i, i, 0.0);
  }
  if (p <= centre(bands.front())) return f(0, 0, 0.0);
  if (p >= centre(bands.back())) return f(bands.size() - 1, bands.size() - 1, 0.0);
  std::size_t j = 1;
  while (p > centre(bands[j])) ++j;
  const double w = (p - centre(bands[j - 1])) / (centre(bands[j]) - centre(bands[j - 1]));
  return f(j - 1, j, w);
}

}  // namespace

GainSchedule::GainSchedule(GainScheduleParams params)
    : opening_(validated_ascending(std::move(params.opening), "opening")),
      closing_(validated_ascending(std::move(params.closing), "closing")),
      lookup_(params.lookup) {}

PidGains GainSchedule::gains(double p, int direction) const noexcept {
  const auto& b = bands(direction);
  return schedule(b, lookup_, p, [&](std::size_t i, std::size_t j, double w) {
    return PidGains{lerp(b[i].gains.kp, b[j].gains.kp, w), lerp(b[i].gains.ti_s, b[j].gains.ti_s, w),
                    lerp(b[i].gains.td_s, b[j].gains.td_s, w)};
  });
}

FopdtModel GainSchedule::model(double p, int direction) const noexcept {
  const auto& b = bands(direction);
  return schedule(b, lookup_, p, [&](std::size_t i, std::size_t j, double w) {
    return FopdtModel{lerp(b[i].model.k, b[j].model.k, w), lerp(b[i].model.tau_s, b[j].model.tau_s, w),
                      lerp(b[i].model.delay_s, b[j].model.delay_s, w)};
  });
}

GainScheduleParams paper000_table3(ScheduleLookup lookup) {
  GainScheduleParams p;
  p.lookup = lookup;
  // 000 Table 3, in its row order (14–7 bar then 7–6 bar).
  p.opening = {{14.0, 7.0, {-3.5, 1.2, 0.0}, {-0.2, 1.1, 0.5}},
               {7.0, 6.0, {-7.0, 1.0, 0.0}, {-0.06, 0.96, 0.63}}};
  p.closing = {{14.0, 7.0, {-3.3, 1.0, 0.0}, {-0.21, 1.42, 0.68}},
               {7.0, 6.0, {-8.0, 1.1, 0.0}, {-0.04, 1.1, 0.87}}};
  return p;
}

}  // namespace spray::control
