#pragma once
// Plain data that leaves (or enters) the real-time loop through lock-free queues. The loop fills
// these; non-RT threads turn them into DDS samples, CSV rows and log lines. No heap, fixed sizes.
#include <array>
#include <cstdint>
#include <limits>

#include "spray/daemon/section_mask.hpp"

namespace spray::daemon {

inline constexpr std::size_t kMaxFaults = 16;
inline constexpr std::size_t kNameLen = 24;

using ShortName = std::array<char, kNameLen>;  // NUL-terminated

// One decimated loop sample (DDS Telemetry, CSV row).
struct TelemetrySample {
  int64_t t_ns = 0;                 // loop time, CLOCK_MONOTONIC or simulated
  double p_raw_bar = 0, p_filt_bar = 0, p_set_bar = 0;
  double p_true_bar = -1;           // simulator truth, -1 when not simulated
  double speed_mps = 0, speed_filt_mps = 0;
  double target_rate_lpha = 0, applied_rate_lpha = 0;
  double valve_cmd_v = 0;
  double observer_x_deg = 0, observer_xd_deg = 0, measured_x_deg = 0;
  SectionMask sections_cmd_mask = 0, sections_fb_mask = 0;
  uint32_t active_faults = 0;       // bit i = FaultId i
  uint8_t state = 0;                // SupervisorState
  uint8_t setpoint_status = 0;      // 0 ok, 1 below window, 2 above window, 3 no speed
  ShortName controller{};
};

// Operator / task-controller command into the loop (DDS Command, scenario player).
struct OperatorCommand {
  enum class Kind : uint8_t { TargetRate, SprayOnOff, SelectController, ManualPressure, AutoRate,
                              Sections,
                              SectionsAt, TargetRateAt };  // field job: time-tagged (at_ns)
  Kind kind = Kind::TargetRate;
  uint32_t sequence = 0;            // echoed in the status' last_command_*
  double value = 0;                 // L/ha, bar, or 0/1
  SectionMask sections_mask = 0;
  ShortName controller{};
  int64_t at_ns = 0;                // field job: SectionsAt / TargetRateAt take effect at T (loop time)
};

struct CommandResult {
  uint32_t sequence = 0;
  bool accepted = false;
  std::array<char, 96> reason{};    // why it was rejected, or "ok"
};

}  // namespace spray::daemon

namespace spray::daemon {

// Everything the Status topic carries; produced by the loop at ~2 Hz and on every change.
struct StatusSnapshot {
  int64_t t_ns = 0;
  uint8_t state = 0;                          // SupervisorState
  uint32_t active_faults = 0;                 // bit i = FaultId i
  std::array<uint32_t, kMaxFaults> fault_counts{};  // times each fault became active
  uint32_t transitions = 0;
  // loop
  uint64_t cycles = 0, overruns = 0, skipped_cycles = 0;
  double latency_p50_us = 0, latency_p99_us = 0, latency_max_us = 0;
  uint64_t loop_heap_allocations = 0;         // since the loop started (must stay 0)
  // CAN
  uint64_t can_rx = 0, can_tx = 0, can_tx_dropped = 0, can_error_frames = 0, can_bus_off = 0,
           can_reopens = 0, decode_rejects = 0;
  uint8_t can_state = 0;                      // spray::can::BusState
  // operating point
  double target_rate_lpha = 0, p_set_bar = 0;
  bool spray_on = false, manual_pressure = false;
  ShortName controller{};
  CommandResult last_command{};
  // Whether the target rate is held (control::SetpointStatus: 0 ok, 1 below the nozzle window,
  // 2 above it, 3 no speed, 4 invalid rate) and the ground-speed range in which it would be
  // (NaN when unknown).
  uint8_t setpoint_status = 0;
  double hold_speed_min_mps = std::numeric_limits<double>::quiet_NaN();
  double hold_speed_max_mps = std::numeric_limits<double>::quiet_NaN();
  // field job: how far ahead of T a time-tagged command must arrive (compensation + valve
  // switching + DDS latency), timed commands waiting, and those that came too late for their T.
  double timed_section_lead_s = 0, timed_rate_lead_s = 0;
  uint32_t timed_pending = 0, timed_late = 0;
};

}  // namespace spray::daemon
