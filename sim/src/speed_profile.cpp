#include "spray/sim/speed_profile.hpp"

#include <algorithm>

namespace spray::sim {

double speed_at_mps(std::span<const SpeedPoint> profile, double t_s) noexcept {
  if (profile.empty()) return 0.0;
  if (t_s <= profile.front().t_s) return profile.front().speed_mps;
  if (t_s >= profile.back().t_s) return profile.back().speed_mps;
  const auto it = std::upper_bound(profile.begin(), profile.end(), t_s,
                                   [](double t, const SpeedPoint& p) { return t < p.t_s; });
  const SpeedPoint& b = *it;
  const SpeedPoint& a = *(it - 1);
  const double w = (t_s - a.t_s) / (b.t_s - a.t_s);
  return a.speed_mps + w * (b.speed_mps - a.speed_mps);
}

}  // namespace spray::sim
