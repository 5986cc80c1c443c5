#pragma once
// The simulated rig seen from the bus: a pressure transducer (CiA 404 TPDO every 1 ms), a tractor
// ECU (ISO 11783-7 speed every 100 ms), a valve motor node that drives the plant's motor with the
// last command and stops by itself after 50 ms without one, and a section valve node with
// feedback. Frames go through the same DBC codecs the daemon decodes with.
// Single-threaded: step() is called once per simulation tick. No allocation in step().
#include <cstdint>

#include "spray/can/can_bus.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/devices/ground_speed.hpp"
#include "spray/can/devices/pressure_transducer.hpp"
#include "spray/can/devices/section_valves.hpp"
#include "spray/can/devices/valve_node.hpp"
#include "spray/sim/plant.hpp"

namespace spray::sim {

struct SimulatedRigNodesConfig {
  can::PressureTransducerConfig pressure{};
  can::GroundSpeedConfig speed{};
  can::ValveNodeConfig valve{};
  can::SectionValvesConfig sections{};
  can::SpeedSource speed_source = can::SpeedSource::WheelBased;  // which PGN the tractor sends
  int pressure_period_ms = 1;         // rigs.md: the transducer sends every 1 ms
  int speed_period_ms = 100;          // ISO 11783-7: every 100 ms
  int heartbeat_period_ms = 100;      // CANopen producer heartbeat time (assumption)
  int valve_status_period_ms = 10;    // assumption
  int section_feedback_period_ms = 20;  // assumption
  int valve_command_timeout_ms = 50;  // rigs.md: the node stops its motor after 50 ms of silence
};

// Faults the simulated nodes can be told to show (unit tests now; the HIL fault suite later).
struct SimulatedRigFaults {
  bool pressure_silent = false;       // transducer stops sending
  bool pressure_nan = false;          // transducer sends NaN
  double pressure_offset_bar = 0.0;   // a lying transducer
  bool speed_silent = false;
  bool speed_not_available = false;   // J1939 0xFFFF
  int speed_source_address = -1;      // >= 0: send from this (wrong) source address
  bool valve_heartbeat_silent = false;
  bool valve_ignores_commands = false;  // motor node dead: no motion, no status
  bool valve_stuck = false;           // the node takes commands and drives (its status says so),
                                      // but the valve does not move: jammed, or a broken coupling
  int64_t section_stuck_mask = -1;    // >= 0: feedback forced to this mask
};

struct SimulatedRigNodeStats {
  uint64_t frames_sent = 0, frames_dropped = 0, commands_received = 0, command_timeouts = 0;
};

class SimulatedRigNodes {
 public:
  // Throws std::invalid_argument when the DBC lacks a configured message or signal.
  SimulatedRigNodes(const can::DbcDatabase& db, const SimulatedRigNodesConfig& config,
                    Plant& plant, can::CanBus& bus);

  // One tick at `now_ns`: take the commands on the bus, drive the plant for dt_s with the motor
  // voltage in force, and send every frame that is due. wheel_speed_mps is the speed the tractor
  // ECU measures (with soil noise), forward unless `reverse`.
  void step(int64_t now_ns, double dt_s, double wheel_speed_mps, bool reverse = false) noexcept;

  // A ground-based speed frame (radar, GNSS) now, besides the tractor's wheel speed: the speed
  // magnitude, or "not available" (0xFFFF). A machine selected speed frame (PGN 61474) says
  // which source the tractor chose: selected_source (2 = navigation-based).
  void send_ground_speed(can::SpeedSource source, bool available, double speed_mps, bool reverse,
                         int selected_source = 2) noexcept;

  SimulatedRigFaults& faults() noexcept { return faults_; }
  double motor_voltage_v() const noexcept { return motor_v_; }
  bool motor_enabled() const noexcept { return motor_enabled_; }
  SectionMask section_command_mask() const noexcept { return section_cmd_; }
  const SimulatedRigNodeStats& stats() const noexcept { return stats_; }
  const Plant& plant() const noexcept { return plant_; }

 private:
  bool due(int64_t now_ns, int64_t& next_ns, int period_ms) const noexcept;
  void send(const can::CanFrame& f) noexcept;

  SimulatedRigNodesConfig cfg_;
  Plant& plant_;
  can::CanBus& bus_;
  can::PressureTransducerEmulator transducer_;
  can::GroundSpeedEmulator speed_ecu_;
  can::ValveNodeEmulator valve_;
  can::SectionValves section_codec_;   // decoder of the command side (feedback encoded by hand)
  can::MessageRef section_cmd_msg_, section_fb_msg_;
  can::SignalRef section_cmd_sig_, section_fb_sig_;
  can::HeartbeatEmitter section_heartbeat_;
  can::SignalRef selected_source_sig_;  // PGN 61474 source field, if the DBC has it
  SimulatedRigFaults faults_{};
  SimulatedRigNodeStats stats_{};
  double motor_v_ = 0.0;
  bool motor_enabled_ = false;
  bool timed_out_ = true;
  SectionMask section_cmd_ = 0;
  bool started_ = false;
  int64_t next_pressure_ns_ = 0, next_speed_ns_ = 0, next_heartbeat_ns_ = 0,
          next_valve_status_ns_ = 0, next_section_fb_ns_ = 0;
  double distance_m_ = 0.0;
};

}  // namespace spray::sim
