#include "spray/field/route.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::field {

Route::Route(std::vector<RouteLeg> legs) : legs_(std::move(legs)) {
  if (legs_.empty()) throw std::invalid_argument("route: no legs");
  cum_.push_back(0.0);
  for (std::size_t l = 0; l < legs_.size(); ++l) {
    const auto& leg = legs_[l];
    if (!(leg.speed_mps > 0.0)) throw std::invalid_argument("route: leg " + std::to_string(l) + ": speed_mps must be > 0");
    for (std::size_t i = 1; i < leg.points.size(); ++i) {
      const double len = norm(leg.points[i] - leg.points[i - 1]);
      if (len <= 1e-9) continue;
      a_.push_back(leg.points[i - 1]);
      b_.push_back(leg.points[i]);
      leg_of_.push_back(static_cast<int>(l));
      cum_.push_back(cum_.back() + len);
    }
  }
  if (a_.empty()) throw std::invalid_argument("route: no leg with two distinct points");
}

RoutePose Route::at(double s) const noexcept {
  RoutePose p;
  const double total = cum_.back();
  p.finished = s > total;
  s = std::clamp(s, 0.0, total);
  // Segment k covers [cum_[k], cum_[k+1]].
  auto it = std::upper_bound(cum_.begin(), cum_.end() - 1, s);
  std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - cum_.begin()) - 1));
  k = std::min(k, a_.size() - 1);
  const Vec2 d = b_[k] - a_[k];
  const double len = cum_[k + 1] - cum_[k];
  const double f = len > 0 ? (s - cum_[k]) / len : 0.0;
  p.position = a_[k] + f * d;
  p.heading_rad = std::atan2(d.x, d.y);
  p.leg = leg_of_[k];
  p.leg_speed_mps = legs_[static_cast<std::size_t>(p.leg)].speed_mps;
  return p;
}

std::vector<SpeedBreakpoint> Route::speed_profile(double accel, double& t_end_s) const {
  std::vector<SpeedBreakpoint> out;
  double t = 0.0;
  std::size_t seg = 0;
  for (std::size_t l = 0; l < legs_.size(); ++l) {
    double len = 0.0;
    while (seg < a_.size() && leg_of_[seg] == static_cast<int>(l)) len += cum_[seg + 1] - cum_[seg], ++seg;
    const double v = legs_[l].speed_mps;
    if (out.empty()) {
      out.push_back({0.0, v});
    } else if (v != out.back().speed_mps) {
      const double half = 0.5 * std::abs(v - out.back().speed_mps) / accel;
      const double prev_v = out.back().speed_mps;
      out.push_back({std::max(out.back().t_s + 1e-3, t - half), prev_v});
      out.push_back({t + half, v});
    }
    t += len / v;
  }
  const double v_last = out.back().speed_mps;
  const double stop = v_last / accel;
  // Ramp down so that the stopping distance ends on the route's end: start at t − stop/2.
  out.push_back({std::max(out.back().t_s + 1e-3, t - 0.5 * stop), v_last});
  out.push_back({t + 0.5 * stop, 0.0});
  t_end_s = t + 0.5 * stop;
  return out;
}

}  // namespace spray::field
