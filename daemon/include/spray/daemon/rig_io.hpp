#pragma once
// The daemon's side of the rig's CAN bus: drains the bus into the device codecs once per cycle
// and sends the valve, section and status frames. Knows the devices, not the control laws.
// RT-safe: no allocation, no blocking, nothing thrown after construction.
#include <array>
#include <cstdint>
#include <optional>

#include "spray/daemon/section_mask.hpp"
#include "spray/can/can_bus.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/devices/ground_speed.hpp"
#include "spray/can/devices/pressure_transducer.hpp"
#include "spray/can/devices/rig_status.hpp"
#include "spray/can/devices/section_valves.hpp"
#include "spray/can/devices/valve_node.hpp"
#include "spray/daemon/clock.hpp"
#include "spray/daemon/latency_histogram.hpp"

namespace spray::daemon {

struct RigIoConfig {
  can::PressureTransducerConfig pressure{};
  can::GroundSpeedConfig speed{};
  can::ValveNodeConfig valve{};
  can::SectionValvesConfig sections{};
  can::RigStatusConfig status{};
  bool send_status = true;
  int status_period_ms = 100;
  int section_command_period_ms = 20;   // also sent at once on every change
};

// What the bus said this cycle.
struct RigInputs {
  bool pressure_new = false;            // a valid sample arrived this cycle
  double pressure_bar = 0.0;            // latest valid sample
  int64_t pressure_rx_ns = 0;           // its receive timestamp (sensor-to-command latency)
  int64_t pressure_age_ns = can::kNeverNs;  // of the latest transducer PDO, valid or not
  bool pressure_valid = false;          // that PDO was accepted
  std::optional<can::GroundSpeedSample> speed;  // fresh speed, if any
  int64_t speed_age_ns = can::kNeverNs;     // of the latest speed frame, valid or not
  bool speed_valid = false;                 // that frame was accepted
  int64_t valve_heartbeat_age_ns = can::kNeverNs;
  SectionMask sections_fb_mask = 0;
  can::BusState bus_state = can::BusState::Active;
  uint64_t frames_this_cycle = 0;
};

class RigIo {
 public:
  static constexpr std::size_t kBatch = 64;

  // Throws std::invalid_argument when the DBC lacks a configured message or signal.
  RigIo(const can::DbcDatabase& db, const RigIoConfig& config, can::CanBus& bus);

  const RigInputs& poll(int64_t now_ns) noexcept;
  void send_valve(double volts, bool enable) noexcept;
  void send_sections(SectionMask mask, int64_t now_ns) noexcept;
  void send_status(const can::RigStatus& status, int64_t now_ns) noexcept;  // rate-limited

  // Sensor-to-command latency (benchmarks.md): from the receive stamp of the pressure frame that
  // was new this cycle to the moment send_valve() hands the command computed from it to the bus,
  // read on `clock` (the loop's clock: CLOCK_MONOTONIC, the axis SocketCAN stamps are shifted
  // onto, or simulated time). Null (the default): nothing is recorded.
  void set_latency_clock(const Clock* clock) noexcept { latency_clock_ = clock; }
  const LatencyHistogram& sensor_to_command() const noexcept { return sensor_to_command_; }

  const RigInputs& inputs() const noexcept { return in_; }
  uint64_t decode_rejects() const noexcept;
  uint64_t unknown_frames() const noexcept { return unknown_frames_; }
  can::CanBus& bus() noexcept { return bus_; }
  const can::PressureTransducer& transducer() const noexcept { return transducer_; }
  const can::GroundSpeed& speed() const noexcept { return speed_; }
  const can::ValveNode& valve() const noexcept { return valve_; }
  const can::SectionValves& sections() const noexcept { return sections_; }

 private:
  RigIoConfig cfg_;
  can::CanBus& bus_;
  can::PressureTransducer transducer_;
  can::GroundSpeed speed_;
  can::ValveNode valve_;
  can::SectionValves sections_;
  std::optional<can::RigStatusCodec> status_codec_;
  std::array<can::CanFrame, kBatch> rx_{};
  RigInputs in_{};
  uint64_t unknown_frames_ = 0;
  can::Freshness pressure_frame_, speed_frame_;
  bool pressure_last_ok_ = false, speed_last_ok_ = false;
  SectionMask last_section_mask_ = ~SectionMask{0};
  int64_t next_section_ns_ = 0, next_status_ns_ = 0;
  const Clock* latency_clock_ = nullptr;
  int64_t latency_rx_ns_ = -1;  // stamp of this cycle's new pressure sample; -1: none pending
  LatencyHistogram sensor_to_command_{};  // preallocated: record() never allocates
};

}  // namespace spray::daemon
