#pragma once
// The world around the controller when it is simulated: the plant (Rig A or Rig B), the vehicle
// on its speed profile, the CAN nodes that put both on a bus, and the benchmark metrics taken on
// the plant's noise-free pressure. Used in-process by spray-rigd --sim and on vcan by
// spray-rig-sim. Single-threaded; step() does not allocate.
#include <cstdint>
#include <memory>
#include <optional>

#include "spray/can/can_bus.hpp"
#include "spray/can/dbc.hpp"
#include "spray/sim/metrics_recorder.hpp"
#include "spray/sim/plant.hpp"
#include "spray/sim/rig_a_params.hpp"
#include "spray/sim/rig_b_params.hpp"
#include "spray/sim/scenario.hpp"
#include "spray/sim/simulated_rig_nodes.hpp"
#include "spray/sim/ground_speed_sensor.hpp"
#include "spray/sim/vehicle.hpp"

namespace spray::can {
class VirtualCanBus;
}

namespace spray::sim {

enum class PlantKind : uint8_t { RigA, RigB };

struct SimConfig {
  PlantKind plant = PlantKind::RigA;
  uint64_t seed = 1;
  RigAParams rig_a{};
  RigBParams rig_b{};
  SimulatedRigNodesConfig nodes{};
  double default_speed_mps = 2.0;     // without a scenario
  double initial_pressure_bar = -1;   // < 0: the plant's own initial state (Rig A only)
  // Metrics: |u| above this counts as the motor driven (the daemon's dead-zone c0 for a motor
  // valve; 0 for a time-proportioning valve, whose pulses are its only non-zero commands).
  double actuator_driven_threshold_v = 0.0;
};

std::unique_ptr<Plant> make_plant(const SimConfig& config);

class SimWorld {
 public:
  // `scenario` (may be null) gives the speed profile and soil noise.
  SimWorld(const SimConfig& config, const can::DbcDatabase& db, can::CanBus& bus,
           const Scenario* scenario, double duration_s, double dt_s);

  // Vehicle, nodes and plant advance to now_ns (the first call fixes t = 0).
  void step(int64_t now_ns) noexcept;
  // The controller's set point in force at now_ns and the operator's intent, for the metrics.
  void record(int64_t now_ns, double p_set_bar, bool spray_on, double target_rate_lpha) noexcept;

  double time_s(int64_t now_ns) const noexcept {
    return started_ ? static_cast<double>(now_ns - t0_ns_) * 1e-9 : 0.0;
  }
  Plant& plant() noexcept { return *plant_; }
  const Plant& plant() const noexcept { return *plant_; }
  SimulatedRigNodes& nodes() noexcept { return *nodes_; }
  const MetricsRecorder& metrics() const noexcept { return metrics_; }
  const Vehicle& vehicle() const noexcept { return *vehicle_; }
  // The scenario's radar and GNSS ([radar], [gnss]); disabled when it has none.
  const GroundSpeedSensor& radar() const noexcept { return radar_; }
  const GroundSpeedSensor& gnss() const noexcept { return gnss_; }
  // The in-process hub the rig is on, when there is one (fault scripts: bus-off, link down).
  can::VirtualCanBus* hub() noexcept { return hub_; }
  void set_hub(can::VirtualCanBus* hub) noexcept { hub_ = hub; }

 private:
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<SimulatedRigNodes> nodes_;
  std::unique_ptr<Vehicle> vehicle_;
  GroundSpeedSensor radar_, gnss_;
  MetricsRecorder metrics_;
  double dt_s_;
  int64_t t0_ns_ = 0;
  bool started_ = false;
  can::VirtualCanBus* hub_ = nullptr;
};

}  // namespace spray::sim
