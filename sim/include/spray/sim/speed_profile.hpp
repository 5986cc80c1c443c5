#pragma once
// Piecewise-linear ground-speed profile: the speed ramps linearly between breakpoints, is the
// first point's speed before it and holds the last point's speed after it. Signed: < 0 = reverse.
#include <span>

namespace spray::sim {

struct SpeedPoint {
  double t_s = 0.0;
  double speed_mps = 0.0;
};

// Breakpoints must be sorted by strictly increasing t_s (validated where scenarios are built).
// Empty profile → 0. Allocation-free (binary search).
double speed_at_mps(std::span<const SpeedPoint> profile, double t_s) noexcept;

}  // namespace spray::sim
