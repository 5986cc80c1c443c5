#pragma once
// A vehicle route in the local frame: legs (polylines), each driven at its own speed. The
// simulator moves the vehicle by its true travelled distance; at(distance) gives the pose there.
// Speed changes between legs ramp at a fixed acceleration, centred on the leg boundary, so the
// time-distance relation stays the nominal one.
#include <cstddef>
#include <vector>

#include "spray/field/geometry.hpp"

namespace spray::field {

struct RouteLeg {
  std::vector<Vec2> points;
  double speed_mps = 0.0;
};

struct RoutePose {
  Vec2 position{};
  double heading_rad = 0.0;  // clockwise from (grid) north
  int leg = 0;
  double leg_speed_mps = 0.0;
  bool finished = false;     // past the end
};

struct SpeedBreakpoint {
  double t_s, speed_mps;
};

class Route {
 public:
  // Throws std::invalid_argument on no legs, a leg with < 2 distinct points or speed ≤ 0.
  explicit Route(std::vector<RouteLeg> legs);
  double length_m() const noexcept { return cum_.back(); }
  RoutePose at(double distance_m) const noexcept;
  // Time profile for the simulated vehicle: each leg at its speed, changes ramped at accel_mps2,
  // then 0 after the end (t_end_s).
  std::vector<SpeedBreakpoint> speed_profile(double accel_mps2, double& t_end_s) const;
  const std::vector<RouteLeg>& legs() const noexcept { return legs_; }

 private:
  std::vector<RouteLeg> legs_;
  // Flattened segments.
  std::vector<Vec2> a_, b_;
  std::vector<int> leg_of_;
  std::vector<double> cum_;  // cumulative length at each segment start, + total at the end
};

}  // namespace spray::field
