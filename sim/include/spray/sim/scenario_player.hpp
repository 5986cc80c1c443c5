#pragma once
// Answers, for a time t, what the scenario asks: true speed, target rate or manual set point,
// which sections the operator wants open, spray on/off. Queries are allocation-free (binary
// search over the event lists) and do not depend on call order.
#include <limits>

#include "spray/sim/scenario.hpp"

namespace spray::sim {

struct ScenarioSample {
  double speed_mps = 0.0;  // true ground speed, magnitude (profile; no soil noise)
  Direction direction = Direction::Forward;
  double target_rate_l_per_ha = std::numeric_limits<double>::quiet_NaN();  // NaN: manual pressure
  double p_set_bar = std::numeric_limits<double>::quiet_NaN();             // NaN: rate source
  SectionMask sections = kAllSections;
  bool spray_on = true;
  bool finished = false;  // t ≥ duration
};

class ScenarioPlayer {
 public:
  explicit ScenarioPlayer(Scenario scenario);  // validates: throws std::invalid_argument

  ScenarioSample at(double t_s) const noexcept;
  double duration_s() const noexcept { return scenario_.duration_s; }
  const Scenario& scenario() const noexcept { return scenario_; }

 private:
  Scenario scenario_;
};

}  // namespace spray::sim
