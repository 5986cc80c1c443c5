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
  // Job totals (control/job_totals.hpp): measured pressure through the nozzle model, measured
  // speed, section feedback; since the daemon started.
  double job_area_ha = 0, job_volume_l = 0, job_spraying_s = 0;
  // Below this ground speed an applied rate means nothing (the machine is stopping or starting:
  // the supervisor's speed_resume_mps): the dashboard neither shows nor charts it there.
  double rate_min_speed_mps = 0;
  // Section valves' learnt timing (docs/section-valves.md): per section, command → end position
  // and its uncertainty; sections slowing (maintenance) or slower than section_mismatch_ms; the
  // time from a section request now to half travel (max over sections), for task controllers.
  uint8_t section_count = 0;
  std::array<double, kMaxSections> section_open_s{}, section_close_s{};
  std::array<double, kMaxSections> section_open_unc_s{}, section_close_unc_s{};
  std::array<double, kMaxSections> section_open_first_s{}, section_close_first_s{};  // job's first
  SectionMask section_slowed_mask = 0, section_deadline_short_mask = 0;
  double section_lead_open_s = 0, section_lead_close_s = 0;
  // Speed fusion: wheel + ground source (control/speed_fusion.hpp). NaN while inactive.
  bool speed_fusion_active = false;  // a ground-based speed has been seen; the set point uses the fusion
  double speed_slip = std::numeric_limits<double>::quiet_NaN();        // estimated slip, fraction (f̂ / calibration − 1)
  double speed_slip_sigma = std::numeric_limits<double>::quiet_NaN();  // its 1σ
  double speed_fused_mps = std::numeric_limits<double>::quiet_NaN();
  double speed_fused_sigma_mps = std::numeric_limits<double>::quiet_NaN();
  uint8_t speed_ground_source = 0;   // control::GroundSpeedSourceKind: 0 none, 1 radar, 2 gnss, 3 machine
  double speed_ground_age_s = std::numeric_limits<double>::quiet_NaN();
  bool speed_ground_dropout = false;   // warning: ground source silent beyond speed_fusion.dropout_warn_s
  bool speed_sources_disagree = false; // warning: wheel and ground beyond the bound (spin, blocked radar)
  // field job: how far ahead of T a time-tagged command must arrive (compensation + valve
  // switching + DDS latency), timed commands waiting, and those that came too late for their T.
  double timed_section_lead_s = 0, timed_rate_lead_s = 0;
  uint32_t timed_pending = 0, timed_late = 0;
  // Section valves' learnt dead time and the return valve's learnt delay (docs/section-valves.md).
  // Dead time per section and direction: the estimate, the window the plans take [lo, hi], and the
  // pressure onsets it was fitted from (0: the prior [0, dead_max_s], or told when dead_told).
  std::array<double, kMaxSections> section_open_dead_s{}, section_close_dead_s{};
  std::array<double, kMaxSections> section_open_dead_lo_s{}, section_open_dead_hi_s{};
  std::array<double, kMaxSections> section_close_dead_lo_s{}, section_close_dead_hi_s{};
  std::array<uint16_t, kMaxSections> section_open_dead_onsets{}, section_close_dead_onsets{};
  bool section_dead_told = false;  // every valve told, each way (one told valve: lo == hi, 0 onsets)
  // Return valve's delay learnt from the pressure's onset (lower: the move lowers the pressure),
  // NaN while nothing is learnt; samples 0 with a value: only a lower bound seen so far. The
  // identified delays (config) beside them; all NaN when the compensator is off.
  double return_delay_lower_s = std::numeric_limits<double>::quiet_NaN();
  double return_delay_raise_s = std::numeric_limits<double>::quiet_NaN();
  uint32_t return_delay_lower_samples = 0, return_delay_raise_samples = 0;
  double return_delay_lower_identified_s = std::numeric_limits<double>::quiet_NaN();
  double return_delay_raise_identified_s = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace spray::daemon
