#include "spray/sim/sim_world.hpp"

#include <cmath>

#include "spray/sim/rig_a_plant.hpp"
#include "spray/sim/rig_b_plant.hpp"

namespace spray::sim {
namespace {

MetricsOptions metrics_options(const SimConfig& config, const Scenario* scenario) {
  MetricsOptions o;
  o.actuator_driven_threshold_v = config.actuator_driven_threshold_v;
  const bool rig_a = config.plant == PlantKind::RigA;
  o.position_unit = rig_a ? PositionUnit::Degrees : PositionUnit::Percent;
  const auto& boom = rig_a ? config.rig_a.boom : config.rig_b.boom;
  const SectionMask all = all_sections_mask(static_cast<int>(boom.nozzles_per_section.size()));
  if (scenario != nullptr)
    for (const auto& e : scenario->sections) o.section_requests.push_back({e.t_s, e.open & all});
  return o;
}

}  // namespace

std::unique_ptr<Plant> make_plant(const SimConfig& config) {
  if (config.plant == PlantKind::RigB) return std::make_unique<RigBPlant>(config.rig_b, config.seed);
  auto p = std::make_unique<RigAPlant>(config.rig_a, config.seed);
  if (config.initial_pressure_bar >= 0) p->reset_to_pressure(config.initial_pressure_bar);
  return p;
}

SimWorld::SimWorld(const SimConfig& config, const can::DbcDatabase& db, can::CanBus& bus,
                   const Scenario* scenario, double duration_s, double dt_s)
    : plant_(make_plant(config)),
      radar_(scenario != nullptr ? scenario->radar : GroundSensorParams{}),
      gnss_(scenario != nullptr ? scenario->gnss : GroundSensorParams{}),
      metrics_(duration_s, dt_s, metrics_options(config, scenario)),
      dt_s_(dt_s) {
  nodes_ = std::make_unique<SimulatedRigNodes>(db, config.nodes, *plant_, bus);
  std::vector<SpeedPoint> profile{{0.0, config.default_speed_mps}};
  VehicleParams vp{};
  vp.seed = config.seed;
  if (scenario != nullptr) {
    profile = scenario->speed;
    vp = scenario->vehicle;
  }
  vehicle_ = std::make_unique<Vehicle>(std::move(profile), vp);
}

void SimWorld::step(int64_t now_ns) noexcept {
  double dt = dt_s_;
  if (!started_) {
    started_ = true;
    t0_ns_ = now_ns;
    dt = 0.0;
  }
  vehicle_->step(dt);
  const bool reverse = vehicle_->direction() == Direction::Reverse;
  nodes_->step(now_ns, dt, vehicle_->wheel_speed_mps(), reverse);
  const double t = time_s(now_ns);
  for (GroundSpeedSensor* s : {&radar_, &gnss_}) {
    if (!s->params().enabled) continue;
    const GroundSensorFrame f =
        s->step(t, vehicle_->true_speed_at_mps(t - s->params().latency_s));
    if (f.due)
      nodes_->send_ground_speed(s->params().bus == GroundSensorBus::GroundBased
                                    ? can::SpeedSource::GroundBased
                                    : can::SpeedSource::MachineSelected,
                                f.available, f.speed_mps, reverse, s->params().selected_source);
  }
}

void SimWorld::record(int64_t now_ns, double p_set_bar, bool spray_on,
                      double target_rate_lpha) noexcept {
  MetricsSample m{};
  m.t_s = time_s(now_ns);
  m.p_set_bar = p_set_bar;
  m.p_true_bar = plant_->true_pressure_bar();
  m.open_nozzles = plant_->effective_open_nozzles();
  m.spraying = spray_on && m.open_nozzles > 0.0;
  m.nozzle_flow_lpm = plant_->nozzle_flow_lpm();
  m.speed_mps = vehicle_->true_speed_mps();
  m.target_rate_l_per_ha = target_rate_lpha;
  m.nozzle_spacing_m = plant_->boom().nozzle_spacing_m;
  m.actuator_u_v = nodes_->motor_voltage_v();  // what the valve node applies this cycle
  m.actuator_position = plant_->actuator_position();
  m.sections_commanded = nodes_->section_command_mask();
  metrics_.record(m);
}

}  // namespace spray::sim
