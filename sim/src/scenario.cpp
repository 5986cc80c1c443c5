#include "spray/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::sim {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("Scenario." + field + ": " + what);
}

template <class Event>
void check_times(const std::vector<Event>& events, const char* name, double duration_s) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    const double t = events[i].t_s;
    const std::string f = std::string(name) + "[" + std::to_string(i) + "].t_s";
    if (!std::isfinite(t) || t < 0.0 || t > duration_s) fail(f, "must lie within [0, duration_s]");
    if (i > 0 && !(t > events[i - 1].t_s)) fail(f, "times must increase strictly");
  }
  // Every list starts at t = 0, so the state before its first event is never a guess.
  if (!events.empty() && events.front().t_s != 0.0) {
    fail(std::string(name) + "[0].t_s", "the first point must be at t_s = 0");
  }
}

}  // namespace

void validate(const Scenario& s) {
  if (s.name.empty()) fail("name", "must not be empty");
  if (s.rig != "rig-a" && s.rig != "rig-b") fail("rig", "must be \"rig-a\" or \"rig-b\"");
  if (!(s.duration_s > 0.0) || !std::isfinite(s.duration_s)) fail("duration_s", "must be positive");
  if (s.speed.empty()) fail("speed", "needs at least one point");
  check_times(s.speed, "speed", s.duration_s);
  for (std::size_t i = 0; i < s.speed.size(); ++i) {
    const double v = s.speed[i].speed_mps;
    if (!std::isfinite(v) || std::abs(v) > 20.0) {
      fail("speed[" + std::to_string(i) + "].speed_mps", "must be finite, |v| <= 20 m/s");
    }
  }
  if (!(s.vehicle.soil_noise_mps >= 0.0) || s.vehicle.soil_noise_mps > 5.0) {
    fail("vehicle.soil_noise_mps", "must lie within [0, 5]");
  }
  if (!(s.vehicle.soil_noise_period_s > 0.0) || !std::isfinite(s.vehicle.soil_noise_period_s)) {
    fail("vehicle.soil_noise_period_s", "must be positive");
  }
  check_times(s.pressure_set, "pressure_set", s.duration_s);
  check_times(s.target_rate, "target_rate", s.duration_s);
  check_times(s.sections, "sections", s.duration_s);
  check_times(s.spray, "spray", s.duration_s);
  for (std::size_t i = 0; i < s.pressure_set.size(); ++i) {
    const double p = s.pressure_set[i].p_bar;
    if (!std::isfinite(p) || p < 0.0 || p > 50.0) {
      fail("pressure_set[" + std::to_string(i) + "].p_bar", "must lie within [0, 50] bar");
    }
  }
  for (std::size_t i = 0; i < s.target_rate.size(); ++i) {
    const double r = s.target_rate[i].rate_l_per_ha;
    if (!std::isfinite(r) || r < 0.0 || r > 5000.0) {
      fail("target_rate[" + std::to_string(i) + "].rate_l_per_ha", "must lie within [0, 5000] L/ha");
    }
  }
  if (s.set_point == SetPointSource::Pressure) {
    if (s.pressure_set.empty()) fail("pressure_set", "needs at least one point (set_point = pressure)");
    if (!s.target_rate.empty()) fail("target_rate", "not allowed with set_point = pressure");
  } else {
    if (s.target_rate.empty()) fail("target_rate", "needs at least one point (set_point = rate)");
    if (!s.pressure_set.empty()) fail("pressure_set", "not allowed with set_point = rate");
  }
}

}  // namespace spray::sim
