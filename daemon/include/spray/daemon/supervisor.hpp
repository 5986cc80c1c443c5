#pragma once
// The safety supervisor: a pure state machine called once per control cycle. It turns the health
// of the inputs (ages, validity, limits, bus state, overruns) into a state and into reaction
// flags the loop applies to the controller's output. No I/O, no clocks (time comes in as now_ns),
// no allocation, no exceptions after construction.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "spray/daemon/section_mask.hpp"
#include "spray/can/can_bus.hpp"
#include "spray/daemon/fault_ids.hpp"

namespace spray::daemon {

inline constexpr int64_t kNsPerMs = 1'000'000;
inline constexpr int64_t kAgeNever = std::numeric_limits<int64_t>::max();  // "never received"

// Defaults: Rig A at 1 kHz. Every deadline is "the condition has held for at least this long";
// every clear time is "the condition has been absent for at least this long".
struct SupervisorConfig {
  // Pressure transducer (a frame every 1 ms).
  int64_t pressure_stale_ns = 5 * kNsPerMs;            // 5 periods without a frame
  int64_t pressure_invalid_ns = 5 * kNsPerMs;          // frames arrive but are rejected
  int64_t pressure_close_sections_ns = 500 * kNsPerMs; // without good pressure: close sections too
  int64_t pressure_clear_ns = 100 * kNsPerMs;
  // Over-pressure, on the filtered pressure. Rig A's check valve opens at 7 bar (002 §2).
  double soft_limit_bar = 6.5;
  int64_t soft_limit_ns = 20 * kNsPerMs;
  double hard_limit_bar = 6.9;
  int64_t hard_limit_ns = 10 * kNsPerMs;
  int64_t over_pressure_clear_ns = 1000 * kNsPerMs;
  // Relief: drive the valve at this signed voltage (the direction that lowers pressure) while the
  // filtered pressure is above relief_release_bar, then hold it. Rig A: pressure rises with the
  // valve angle and the angle with u (002 eq. 1), so negative; 6 V clears the 3 V dead zone
  // (assumption, rigs.md).
  double relief_voltage_v = -6.0;
  double relief_release_bar = 6.0;
  // Ground speed (ISO 11783-7, a message every 100 ms; AgIsoStack++ calls it stale at 300 ms).
  int64_t speed_stale_ns = 300 * kNsPerMs;
  int64_t speed_invalid_ns = 300 * kNsPerMs;
  int64_t speed_hold_ns = 1000 * kNsPerMs;  // hold the last set point this long, then stop
  int64_t speed_clear_ns = 500 * kNsPerMs;
  double speed_min_mps = 0.3;     // below: sections off, valve held (Holding)
  double speed_resume_mps = 0.4;  // hysteresis: spraying resumes at or above
  // Valve node heartbeat (CANopen, every 100 ms).
  int64_t valve_heartbeat_timeout_ns = 350 * kNsPerMs;
  int64_t valve_heartbeat_clear_ns = 500 * kNsPerMs;
  // Section valves: feedback compared with the command on these bits.
  SectionMask section_monitor_mask = ~SectionMask{0};
  int64_t section_mismatch_ns = 500 * kNsPerMs;         // alarm
  int64_t section_mismatch_close_ns = 2000 * kNsPerMs;  // since the mismatch began: close, latch
  int64_t section_mismatch_clear_ns = 500 * kNsPerMs;
  // CAN bus.
  int64_t bus_clear_ns = 1000 * kNsPerMs;
  // Loop.
  uint32_t overrun_streak_limit = 10;
  int64_t overrun_clear_ns = 1000 * kNsPerMs;
  // Valve not responding (control/valve_response_monitor.hpp, Rig A): driven, and the pressure
  // does not follow, for this long. Latched: the motor stays stopped until the operator switches
  // spraying off and on, which is also the retry.
  int64_t valve_not_responding_ns = 500 * kNsPerMs;
  int64_t valve_not_responding_clear_ns = 1000 * kNsPerMs;
  // Dose: applied rate off the target while spraying.
  double off_rate_tolerance_pct = 5.0;
  int64_t off_rate_ns = 5000 * kNsPerMs;
  int64_t off_rate_clear_ns = 1000 * kNsPerMs;
  // Start-up: input faults are not judged until pressure and valve heartbeat are fresh, or this
  // long after the first step, whichever comes first.
  int64_t startup_grace_ns = 1000 * kNsPerMs;
  // Unloading: when the daemon closes every section while the law is not running, a
  // constant-flow pump pushes the pressure to the check valve at once (rigs.md hydraulic
  // balance). For this long after the closing it drives toward relief (blind if the pressure is
  // unknown) and does not judge over-pressure, which it caused itself.
  int64_t unload_ns = 2000 * kNsPerMs;
};

// Throws std::invalid_argument naming the field ("SupervisorConfig.hard_limit_bar must be ...").
void validate(const SupervisorConfig& config);

// What the loop knows this cycle. Ages are "now minus the arrival of the latest frame".
struct SupervisorInputs {
  int64_t now_ns = 0;
  // Pressure: age of the latest frame, valid or not; valid = that frame's value was accepted.
  bool pressure_valid = false;
  int64_t pressure_age_ns = kAgeNever;
  double pressure_filtered_bar = 0;
  // Speed: the same, for the wheel- or ground-based speed message.
  bool speed_valid = false;
  int64_t speed_age_ns = kAgeNever;
  double speed_mps = 0;
  int64_t valve_heartbeat_age_ns = kAgeNever;
  SectionMask sections_cmd_mask = 0;  // what was last sent to the section valves
  SectionMask sections_fb_mask = 0;   // what they report
  spray::can::BusState bus_state = spray::can::BusState::Active;
  uint32_t overrun_streak = 0;     // consecutive overrun cycles up to this one
  double applied_rate_lpha = 0;
  double target_rate_lpha = 0;
  bool spray_requested = false;    // operator / task controller
  // The valve response monitor, when the rig has one: judged = it could tell this cycle (false:
  // no monitor, pressure not good or outside the map's band while driven, holding off after a
  // section change); not_responding = driven, and the pressure does not follow.
  bool valve_response_judged = false;
  bool valve_not_responding = false;
  // Section valves judged each against its own measured time (section_timing_estimator.hpp):
  // section_mismatch when a monitored section is overdue, no common deadline.
  bool section_deadlines_per_valve = false;
  SectionMask sections_overdue_mask = 0;
  // Speed fusion's warnings, already timed by it ([speed_fusion] dropout_warn_s,
  // disagreement_confirm_s / _clear_s); false while no ground source is fused.
  bool speed_ground_dropout = false;
  bool speed_sources_disagree = false;
};

// What the loop must do this cycle. Exactly one of allow_control, motor_stop, drive_to_relief
// is true: the law's output, 0 V (the valve holds where it is), or relief_voltage_v.
struct SupervisorDecision {
  SupervisorState state = SupervisorState::Starting;
  uint32_t active_faults = 0;  // bit i = FaultId i, every fault currently active
  uint32_t alarms = 0;         // the active faults that only inform (state not changed by them)
  bool allow_control = false;
  bool motor_stop = true;
  bool drive_to_relief = false;
  double relief_voltage_v = 0;  // the voltage to apply when drive_to_relief
  bool close_sections = true;
  bool hold_setpoint = false;   // freeze the pressure set point (speed unknown)
  FaultId cause = FaultId::Count;  // the fault that set the state; Count when none
};

struct SupervisorEvent {
  enum class Kind : uint8_t { StateChange, FaultRaised, FaultCleared };
  Kind kind = Kind::StateChange;
  int64_t t_ns = 0;
  SupervisorState from = SupervisorState::Starting;
  SupervisorState to = SupervisorState::Starting;
  FaultId fault = FaultId::Count;  // raised/cleared fault, or the cause of a state change
  uint32_t active_faults = 0;      // after the event
};

constexpr std::string_view to_string(SupervisorEvent::Kind k) {
  switch (k) {
    case SupervisorEvent::Kind::StateChange: return "state";
    case SupervisorEvent::Kind::FaultRaised: return "raised";
    case SupervisorEvent::Kind::FaultCleared: return "cleared";
  }
  return "?";
}

class Supervisor {
 public:
  static constexpr std::size_t kEventCapacity = 64;

  explicit Supervisor(const SupervisorConfig& config = {});  // validates: may throw

  // One cycle. Real-time safe: no allocation, no locks, never throws.
  const SupervisorDecision& step(const SupervisorInputs& in) noexcept;
  void reset() noexcept;  // back to Starting; counters and the event log cleared

  const SupervisorDecision& decision() const noexcept { return decision_; }
  SupervisorState state() const noexcept { return decision_.state; }
  const SupervisorConfig& config() const noexcept { return config_; }
  const std::array<uint32_t, kFaultCount>& fault_counts() const noexcept { return counts_; }
  uint32_t transitions() const noexcept { return transitions_; }

  // Moves up to out.size() pending events (oldest first) into out; returns how many. When more
  // than kEventCapacity pile up between drains the oldest are overwritten and counted here.
  std::size_t drain_events(std::span<SupervisorEvent> out) noexcept;
  std::size_t pending_events() const noexcept { return event_count_; }
  uint64_t events_dropped() const noexcept { return events_dropped_; }

 private:
  enum class Cond : uint8_t { Absent, Present, Unknown };
  struct Track {
    int64_t present_since = 0;  // valid while present_run
    int64_t absent_since = 0;   // valid while absent_run
    bool present_run = false;
    bool absent_run = false;
    bool active = false;
    bool latched = false;       // clearing also needs the operator's spray off
    bool acknowledged = false;  // spray off seen since the condition went (latched faults)
  };

  void update(FaultId f, Cond c, int64_t detect_ns, int64_t clear_ns, bool latching,
              const SupervisorInputs& in) noexcept;
  void push(const SupervisorEvent& e) noexcept;
  bool active(FaultId f) const noexcept { return tracks_[static_cast<std::size_t>(f)].active; }
  Track& track(FaultId f) noexcept { return tracks_[static_cast<std::size_t>(f)]; }

  SupervisorConfig config_;
  SupervisorDecision decision_{};
  std::array<Track, kFaultCount> tracks_{};
  std::array<uint32_t, kFaultCount> counts_{};
  uint32_t transitions_ = 0;
  bool started_ = false;
  bool starting_ = true;
  int64_t start_ns_ = 0;
  int64_t last_good_pressure_ns_ = 0;
  bool speed_lost_ = false;
  int64_t speed_lost_since_ = 0;
  bool section_escalated_ = false;
  SectionMask prev_sections_cmd_ = 0;
  bool unloading_ = false;
  int64_t unload_since_ = 0;
  std::array<SupervisorEvent, kEventCapacity> events_{};
  std::size_t event_head_ = 0;  // oldest
  std::size_t event_count_ = 0;
  uint64_t events_dropped_ = 0;
};

// The fault table: the README's and the tests'. Deadlines and clear times point into
// SupervisorConfig so the table always shows the configured values.
struct FaultTableRow {
  FaultId fault;
  std::string_view detection;
  int64_t SupervisorConfig::*deadline_ns;  // nullptr: as soon as the condition is seen
  int64_t SupervisorConfig::*clear_ns;
  std::string_view reaction;
  SupervisorState state;  // the state the fault leads to (Spraying: alarm only)
  bool latching;          // needs the operator to switch spraying off, then on
};

std::span<const FaultTableRow> supervisor_fault_table() noexcept;
// Markdown table of the rows with the given config's times (configuration time: allocates).
std::string supervisor_fault_table_markdown(const SupervisorConfig& config = {});

}  // namespace spray::daemon
