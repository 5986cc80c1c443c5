#pragma once
// Fault injection for spray-rig-sim (--fault KIND@AT[:FOR]): the rig's own devices misbehave on
// the bus, on the scenario clock, so that the daemon under test sees the fault from outside as it
// would in the field (tests/hil/hil_faults.sh). Each start and end is also announced on the bus
// with a marker frame (kMarkerId), so a candump log dates the injection on the bus's own clock.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spray/can/can_bus.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/signal_codec.hpp"
#include "spray/sim/simulated_rig_nodes.hpp"

namespace spray::rigsim {

// Standard id of the marker frames: data[0] the fault kind (RigFaultKind + 1), data[1] 1 at the
// start, 0 at the end. Outside every shipped DBC; the daemon's kernel filters drop it.
inline constexpr uint32_t kMarkerId = 0x7F0;

enum class RigFaultKind : uint8_t {
  PressureSilent,    // transducer sends nothing
  PressureNan,       // process value NaN
  PressureRange,     // process value 55 bar, beyond the DBC range [-1, 40]
  PressureDlc,       // the TPDO with DLC 2 instead of 4
  SpeedSilent,       // tractor ECU sends nothing
  SpeedNotAvailable, // J1939 0xFFFF
  SpeedError,        // J1939 error indicator 0xFE00
  SpeedWrongSource,  // the speed PGN from SA 0x42 instead of the configured one
  ValveHeartbeatLost,
  ValveStuck,        // the node takes commands and drives (status, heartbeat), the valve does not move
  SectionMismatch,   // section feedback reports section 4 closed whatever the command
  Count
};

std::string_view to_string(RigFaultKind k) noexcept;

struct RigFaultSpec {
  RigFaultKind kind{};
  double at_s = 0;     // on the scenario clock
  double for_s = -1;   // < 0: until the end
};

// "KIND@AT" or "KIND@AT:FOR", e.g. pressure_nan@5:0.3. Throws std::invalid_argument naming the
// problem (unknown kind: lists the known ones).
RigFaultSpec parse_rig_fault(std::string_view text);

// A CanBus in front of the rig's socket: rewrites what the simulated devices send or receive for
// the faults SimulatedRigFaults has no switch for (range, DLC, speed error). RT-safe.
class FaultBus final : public can::CanBus {
 public:
  FaultBus(can::CanBus& inner, const can::DbcDatabase& db);
  can::SendResult send(const can::CanFrame& frame) override;
  std::size_t receive(std::span<can::CanFrame> out) override;
  can::BusState state() const override { return inner_.state(); }
  const can::CanBusStats& stats() const override { return inner_.stats(); }
  void service(int64_t now_ns) override { inner_.service(now_ns); }

  bool pressure_range = false, pressure_dlc = false, speed_error = false;

 private:
  can::CanBus& inner_;
  uint32_t pressure_id_;
  can::SignalRef pressure_signal_;
  std::vector<uint32_t> speed_ids_;  // extended ids of the speed PGNs (any source address)
};

// Turns the faults on and off on the scenario clock and sends the markers. No allocation in apply().
class RigFaultSchedule {
 public:
  explicit RigFaultSchedule(std::vector<RigFaultSpec> specs)
      : specs_(std::move(specs)), active_(specs_.size(), false), pending_(specs_.size(), -1) {}
  // t_s: scenario time. Sends markers through `marker_bus` (the socket, not the FaultBus); a
  // marker the socket drops is sent again next cycle (it then dates the fault a cycle late).
  void apply(double t_s, sim::SimulatedRigFaults& nodes, FaultBus& bus,
             can::CanBus& marker_bus) noexcept;
  std::size_t transitions() const noexcept { return transitions_; }
  bool empty() const noexcept { return specs_.empty(); }

 private:
  std::vector<RigFaultSpec> specs_;
  std::vector<bool> active_;
  std::vector<int8_t> pending_;  // marker not yet on the bus (a full send queue drops it): 0/1
  std::size_t transitions_ = 0;
};

}  // namespace spray::rigsim
