#pragma once
// The supervisor's states and faults, shared by the supervisor, telemetry and the README table.
#include <cstdint>
#include <string_view>

namespace spray::daemon {

enum class SupervisorState : uint8_t { Starting, Spraying, Holding, Safe, Fault, Stopped };

enum class FaultId : uint8_t {
  PressureStale,      // no valid pressure frame for a few periods
  PressureInvalid,    // NaN/out-of-range/error values from the transducer
  OverPressure,       // above the soft limit: drive toward relief
  OverPressureHard,   // above the hard limit: also close the sections
  SpeedStale,         // no valid speed for 300 ms
  SpeedInvalid,       // J1939 error / not-available / wrong source
  SpeedBelowMinimum,  // too slow to spray: sections off (a condition, not a failure)
  ValveHeartbeatLost,
  SectionMismatch,    // section feedback disagrees with the command
  CanBusOff,
  CanErrorPassive,
  OverrunStreak,
  OffRate,            // applied rate off target for 5 s: alarm only
  ValveNotResponding, // driven, but the pressure does not follow (a stuck valve): motor stop
  // speed fusion (control/speed_fusion.hpp): warnings only, no state change
  SpeedGroundDropout,    // the ground-speed source (radar, GNSS) fell silent: wheel + last slip
  SpeedSourcesDisagree,  // wheel and ground speed disagree (wheel spin, a blocked radar)
  Count
};

inline constexpr std::size_t kFaultCount = static_cast<std::size_t>(FaultId::Count);

constexpr std::string_view to_string(SupervisorState s) {
  switch (s) {
    case SupervisorState::Starting: return "starting";
    case SupervisorState::Spraying: return "spraying";
    case SupervisorState::Holding: return "holding";
    case SupervisorState::Safe: return "safe";
    case SupervisorState::Fault: return "fault";
    case SupervisorState::Stopped: return "stopped";
  }
  return "?";
}

constexpr std::string_view to_string(FaultId f) {
  switch (f) {
    case FaultId::PressureStale: return "pressure_stale";
    case FaultId::PressureInvalid: return "pressure_invalid";
    case FaultId::OverPressure: return "over_pressure";
    case FaultId::OverPressureHard: return "over_pressure_hard";
    case FaultId::SpeedStale: return "speed_stale";
    case FaultId::SpeedInvalid: return "speed_invalid";
    case FaultId::SpeedBelowMinimum: return "speed_below_minimum";
    case FaultId::ValveHeartbeatLost: return "valve_heartbeat_lost";
    case FaultId::SectionMismatch: return "section_mismatch";
    case FaultId::CanBusOff: return "can_bus_off";
    case FaultId::CanErrorPassive: return "can_error_passive";
    case FaultId::OverrunStreak: return "overrun_streak";
    case FaultId::OffRate: return "off_rate";
    case FaultId::ValveNotResponding: return "valve_not_responding";
    case FaultId::SpeedGroundDropout: return "speed_ground_dropout";
    case FaultId::SpeedSourcesDisagree: return "speed_sources_disagree";
    case FaultId::Count: break;
  }
  return "?";
}

constexpr uint32_t fault_bit(FaultId f) { return 1u << static_cast<unsigned>(f); }

}  // namespace spray::daemon
