#pragma once
// A scenario (benchmarks.md "Standard scenarios") as plain data: what the operator and the field
// do over time. Shipped as TOML in config/scenarios/ (see scenario_toml.hpp for the format).
#include <cstdint>
#include <string>
#include <vector>

#include "spray/sim/boom.hpp"
#include "spray/sim/ground_speed_sensor.hpp"
#include "spray/sim/speed_profile.hpp"
#include "spray/sim/vehicle.hpp"

namespace spray::sim {

enum class SetPointSource {
  Pressure,  // manual pressure set-point steps (step scenarios)
  Rate       // target rate in L/ha; the controller derives the pressure from the speed
};

struct RatePoint {  // target rate from t_s on (held until the next point)
  double t_s = 0.0;
  double rate_l_per_ha = 0.0;
};
struct PressurePoint {  // manual set point from t_s on
  double t_s = 0.0;
  double p_bar = 0.0;
};
struct SectionEvent {  // sections the operator wants open from t_s on
  double t_s = 0.0;
  SectionMask open = kAllSections;
};
struct SprayEvent {  // master spray switch from t_s on
  double t_s = 0.0;
  bool on = true;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string rig = "rig-a";  // "rig-a" or "rig-b" (config/rig-*.toml)
  double duration_s = 0.0;
  SetPointSource set_point = SetPointSource::Pressure;

  std::vector<SpeedPoint> speed;  // piecewise linear, see speed_profile.hpp
  VehicleParams vehicle{};        // soil noise and its seed
  // Ground-based speed sources the simulated tractor sends besides the wheel ([radar], [gnss]);
  // not enabled (the default): the wheel only, as before.
  GroundSensorParams radar{};
  GroundSensorParams gnss{};

  std::vector<PressurePoint> pressure_set;  // Pressure source only
  std::vector<RatePoint> target_rate;       // Rate source only
  std::vector<SectionEvent> sections;       // none = all open throughout; else first at t = 0
  std::vector<SprayEvent> spray;            // none = on throughout; else first at t = 0
};

// Config-time check (std::invalid_argument naming the field): positive duration, known rig,
// non-empty speed profile, every list starting at t = 0, strictly increasing in t, within [0, duration],
// the set-point list matching the source, finite values in range.
void validate(const Scenario& s);

}  // namespace spray::sim
