#include "spray/sim/scenario_player.hpp"

#include <algorithm>
#include <utility>

namespace spray::sim {
namespace {

// The last event at or before t (events sorted by t_s), or nullptr before the first.
template <class Event>
const Event* last_at_or_before(const std::vector<Event>& events, double t_s) noexcept {
  const auto it = std::upper_bound(events.begin(), events.end(), t_s,
                                   [](double t, const Event& e) { return t < e.t_s; });
  return it == events.begin() ? nullptr : &*(it - 1);
}

}  // namespace

ScenarioPlayer::ScenarioPlayer(Scenario scenario) : scenario_(std::move(scenario)) {
  validate(scenario_);
}

ScenarioSample ScenarioPlayer::at(double t_s) const noexcept {
  ScenarioSample out;
  const double v = speed_at_mps(scenario_.speed, t_s);
  out.speed_mps = v < 0.0 ? -v : v;
  out.direction = v < 0.0 ? Direction::Reverse : Direction::Forward;
  // validate() puts every list's first event at t = 0; before it (t < 0) the first value applies.
  if (scenario_.set_point == SetPointSource::Pressure) {
    const auto* e = last_at_or_before(scenario_.pressure_set, t_s);
    out.p_set_bar = (e ? *e : scenario_.pressure_set.front()).p_bar;
  } else {
    const auto* e = last_at_or_before(scenario_.target_rate, t_s);
    out.target_rate_l_per_ha = (e ? *e : scenario_.target_rate.front()).rate_l_per_ha;
  }
  if (!scenario_.sections.empty()) {
    const auto* e = last_at_or_before(scenario_.sections, t_s);
    out.sections = (e ? *e : scenario_.sections.front()).open;
  }
  if (!scenario_.spray.empty()) {
    const auto* e = last_at_or_before(scenario_.spray, t_s);
    out.spray_on = (e ? *e : scenario_.spray.front()).on;
  }
  out.finished = t_s >= scenario_.duration_s;
  return out;
}

}  // namespace spray::sim
