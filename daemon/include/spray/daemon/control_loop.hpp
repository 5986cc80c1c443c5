#pragma once
// One control cycle, the same on the vehicle, against the in-process simulated rig and on a
// replayed field log: read the bus, filter, compute the set point, let the supervisor decide,
// run the active law, shape the output, command the valve and sections, hand telemetry on.
// Called from the loop thread only. No allocation, no locks, no I/O, no DDS, no logging.
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "spray/daemon/section_mask.hpp"
#include "spray/control/job_totals.hpp"
#include "spray/control/actuator.hpp"
#include "spray/control/actuator_shaping.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/control/section_change_compensator.hpp"
#include "spray/control/section_timing_estimator.hpp"
#include "spray/control/setpoint.hpp"
#include "spray/control/speed_filter.hpp"
#include "spray/control/speed_fusion.hpp"
#include "spray/control/valve_response_monitor.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/cycle_scheduler.hpp"
#include "spray/daemon/loop_channels.hpp"
#include "spray/daemon/rig_io.hpp"
#include "spray/daemon/supervisor.hpp"
#include "spray/daemon/timed_commands.hpp"

namespace spray::daemon {

enum class ActuatorKind : uint8_t { MotorVoltage, TimeProportioning };

struct OperatorLimits {
  double min_rate_lpha = 20.0, max_rate_lpha = 600.0;
  double min_manual_bar = 0.5, max_manual_bar = 6.5;
};

struct ControlLoopConfig {
  double rate_hz = 1000.0;
  control::PressureFilterParams filters{};
  // The law first runs this long after the first pressure sample: the filters start from that
  // one sample, pump ripple and all, and a law initialised from it drives the valve to correct
  // ripple (Rig A: ±0.3 bar, a 12 % dip at start-up). The valve holds meanwhile; relief still
  // acts. 0 = the law runs from the first sample.
  int64_t filter_warmup_ns = 0;
  control::SpeedFilterParams speed_filter{};
  control::SetpointParams setpoint{};
  ActuatorKind actuator = ActuatorKind::MotorVoltage;
  control::MotorVoltageShaperParams motor{};
  control::TimeProportioningParams time_proportioning{};
  control::ValveMotion motion{};  // the identified valve, for feed-forward moves (Rig A)
  // Section-change compensation ([section_compensation]) and the valve model it plans with:
  // Rig A the angle map + balance, Rig B the aperture map (+ balance when it has one).
  control::SectionCompensationParams compensation{};
  bool compensation_uses_aperture_map = false;
  control::ValveMapParams compensation_angle_map{};
  control::StaticMapFeedforwardParams compensation_aperture_map{};
  control::SectionBalanceParams compensation_balance{};
  // A valve that is driven but does not move ([valve_monitor]): motor-voltage valves only.
  bool valve_monitor_enabled = false;
  control::ValveResponseMonitorParams valve_monitor{};
  // While the set point is clamped at the nozzle window the valve rests once the pressure is
  // within this band of it (% of p_set), and drives again beyond twice the band. 0 = off.
  double clamp_rest_band_pct = 0.0;
  std::vector<int> nozzles_per_section{3, 3, 3, 3};
  double target_rate_lpha = 200.0;   // at start-up
  bool spray_on_at_start = true;
  OperatorLimits limits{};
  double telemetry_rate_hz = 100.0;
  double status_rate_hz = 2.0;
  // Section valves' timing learnt online ([section_valves]): plans, mismatch deadlines, leads.
  bool section_timing_enabled = false;
  control::SectionTimingParams section_timing{};
  double section_instant_below_s = 0.03;  // a planned switch shorter than this is instant
  // Speed fusion ([speed_fusion]): once a ground-based speed (PGN 65097, or 61474 when the
  // tractor says it chose a ground or navigation source) has been seen, the set point uses the
  // fused speed through fused_speed_filter; before that, the wheel through speed_filter as ever.
  bool speed_fusion_enabled = true;
  control::SpeedFusionParams speed_fusion{};
  control::SpeedFilterParams fused_speed_filter{};
  // The same for a late ground source (latency > 0, a GNSS): the wheel bridges its latency with
  // its soil noise, so more is left in the fused speed; its own frame noise.
  control::SpeedFilterParams fused_late_speed_filter{};
  double ground_based_latency_s = 0.0;     // PGN 65097 (a radar: none to speak of)
  double machine_selected_latency_s = 0.15;  // PGN 61474 (GNSS: 0.1–0.2 s)
  double machine_selected_sigma_mps = 0.02;  // its 1σ (GNSS Doppler speed); 0: speed_fusion's
  // speed fusion: the set point's preview lead on the fusion's â instead of its filter's own
  bool fused_lead_on_fusion_accel = false;
  // speed fusion, a diagnosis in simulation: one part of the fused set-point speed taken from
  // the truth (set_speed_truth), to measure what that part's error costs on the same passes.
  enum class SpeedTruth : uint8_t { None, LeadAccel, Speed, Knots };
  SpeedTruth speed_truth = SpeedTruth::None;
};

// The operator's (or task controller's) intent, as the loop holds it.
struct OperatorState {
  bool spray_on = true;
  bool manual = false;               // manual pressure set point instead of rate control
  double target_rate_lpha = 200.0;
  double manual_pressure_bar = 0.0;
  SectionMask sections_mask = ~SectionMask{0};  // sections the operator wants open
};

// What the last cycle did (for the simulator runner's metrics and for tests).
struct CycleResult {
  int64_t t_ns = 0;
  double p_raw_bar = 0, p_filt_bar = 0, p_set_bar = 0;
  double speed_mps = 0, speed_for_setpoint_mps = 0;
  control::SpeedFusionState speed_fusion{};  // speed fusion: this cycle's state
  double applied_rate_lpha = 0;
  double valve_cmd_v = 0;
  bool valve_enabled = false;
  bool controlling = false;          // the law ran this cycle
  bool compensating = false;         // a section-change move owned the valve this cycle
  bool clamp_resting = false;        // set point clamped and the valve resting at it
  SectionMask sections_cmd_mask = 0;
  control::SetpointStatus setpoint_status = control::SetpointStatus::NoSpeed;
  control::ControlDiagnostics diag{};
  control::ValveResponseStatus valve_response{};  // NotJudged when the rig has no monitor
};

// Range of the active law's gains (ControlDiagnostics kp/ti/td) over the cycles it ran, and the
// number of cycles that changed one: shows that a fuzzy or scheduled law really retuned itself.
struct GainTrace {
  uint64_t samples = 0;   // cycles with finite gains
  uint64_t changes = 0;   // of those, cycles whose kp, ti or td differs from the previous one
  double kp_min = 0, kp_max = 0, ti_min_s = 0, ti_max_s = 0, td_min_s = 0, td_max_s = 0;
};

// What the valve response monitor said over the run, in cycles: how close the normal operation
// came to the valve_not_responding deadline (the longest run of "not responding").
struct ValveMonitorTrace {
  bool enabled = false;
  uint64_t cycles = 0, judged = 0, driven = 0, not_responding = 0;
  uint64_t longest_not_responding = 0, current_run = 0;
  double max_commanded_deg = 0;  // largest |guaranteed travel| of a window
};

// Builds the actuator ControlLoopConfig::actuator names. Throws std::invalid_argument.
std::unique_ptr<control::Actuator> make_actuator(const ControlLoopConfig& config);
// Builds the section-change compensator, or nullptr when it is disabled. Throws.
std::unique_ptr<control::SectionChangeCompensator> make_section_compensator(
    const ControlLoopConfig& config);

class ControlLoop {
 public:
  ControlLoop(const ControlLoopConfig& config, ControllerBank& laws, Supervisor& supervisor,
              RigIo& io, LoopChannels& channels);

  // One cycle at tick.woke_ns (the loop's notion of now).
  void cycle(const CycleTick& tick, uint32_t overrun_streak) noexcept;

  // Operator commands applied in the loop thread (scenario player, DDS via channels.commands).
  CommandResult apply(const OperatorCommand& cmd) noexcept;
  // Ground truth for telemetry when simulating (-1: unknown).
  void set_truth(double p_true_bar) noexcept { p_true_bar_ = p_true_bar; }
  // The true ground speed and acceleration (simulation only; used by speed_truth).
  void set_speed_truth(double v_mps, double a_mps2) noexcept {
    v_true_mps_ = v_mps;
    a_true_mps2_ = a_mps2;
  }
  // Loop statistics for the Status topic, set by the runner before each cycle.
  void set_loop_stats(const CycleScheduler& sched, uint64_t heap_allocations) noexcept;
  // Publish a status snapshot now (start-up, shutdown).
  void publish_status(int64_t now_ns) noexcept;
  // Safe stop: motor off, sections closed (SIGTERM, end of run).
  void command_safe_stop(int64_t now_ns) noexcept;

  // The boom's sections (nozzles_per_section): a Sections command naming any other is refused.
  SectionMask valid_sections_mask() const noexcept;
  const CycleResult& last() const noexcept { return last_; }
  const OperatorState& operator_state() const noexcept { return op_; }
  const Supervisor& supervisor() const noexcept { return supervisor_; }
  const ControllerBank& laws() const noexcept { return laws_; }
  uint64_t telemetry_dropped() const noexcept { return telemetry_dropped_; }
  const GainTrace& gain_trace() const noexcept { return gains_; }
  const ValveMonitorTrace& valve_monitor_trace() const noexcept { return valve_trace_; }
  const control::JobTotals& job_totals() const noexcept { return job_totals_.totals(); }
  // Section valves: the learnt timing (null when [section_valves] learn = false), and the expected
  // time from a section request issued now until that valve is at half travel: compensation
  // hold-back + dead time + half the switching time. Const, no allocation (task controllers).
  const control::SectionTimingEstimator* section_timing() const noexcept { return timing_.get(); }
  const control::SectionChangeCompensator* section_compensator() const noexcept { return compensator_.get(); }
  double section_lead_s(int section, bool opening) const noexcept;
  double section_lead_max_s(bool opening) const noexcept;
  // Speed fusion: its state, and the wheel calibration learnt from the ground source so far.
  const control::SpeedFusionBank& speed_fusion() const noexcept { return fusion_; }
  const control::WheelCalibrationLearner& wheel_calibration() const noexcept { return calib_; }
  struct SpeedStatusTrace {
    uint64_t published = 0, dropout = 0, disagreement = 0;  // Status snapshots, with each warning
  };
  const SpeedStatusTrace& speed_status_trace() const noexcept { return speed_status_; }
  // Simulated time only: wait (yield) instead of dropping telemetry when the queue is full.
  void set_backpressure(bool on) noexcept { backpressure_ = on; }
  // field job: what time-tagged commands are released ahead by (null: the config's estimate).
  void set_lead_provider(const LeadProvider* p) noexcept { lead_provider_ = p ? p : config_leads_.get(); }
  const LeadProvider& leads() const noexcept { return *lead_provider_; }
  const ConfigLeadProvider& config_leads() const noexcept { return *config_leads_; }
  std::size_t timed_pending() const noexcept { return timed_.size(); }
  uint32_t timed_late() const noexcept { return timed_late_; }
  // field job: time-tagged commands queued, and the least time to spare at receipt (release − now,
  // s; negative: late; +inf before the first).
  uint32_t timed_received() const noexcept { return timed_received_; }
  double timed_min_margin_s() const noexcept { return timed_min_margin_s_; }

 private:
  void push_telemetry() noexcept;
  void trace_gains(const control::ControlDiagnostics& d) noexcept;
  void fill_status(StatusSnapshot& s, int64_t now_ns) const noexcept;
  // Sets the section mask to command: the operator's, or the one before it while a
  // section-change move holds it back. Starts or re-plans the compensation on a new request.
  void schedule_sections(SectionMask wanted, bool law_may_run, double p_set, int64_t now) noexcept;
  bool clamp_rest(const control::SetpointResult& sp, double p_set, double p_filt) noexcept;
  // field job: the hold-back the compensation would plan for a change to `to` now, s.
  // From a section command to its valves' half travel, the slowest changing section.
  double half_travel_s(SectionMask from, SectionMask to) const noexcept;
  double probe_section_lead_s(SectionMask from, SectionMask to) noexcept;
  // The pressure the change would give with the valve standing still stays under the
  // compensation's ceiling (on its model): it may switch without a move of its own.
  bool direct_switch_safe(SectionMask from, SectionMask to) const noexcept;
  // Plans the change from `from` to `wanted` on `comp` (the loop's or the probe's).
  bool begin_plan(control::SectionChangeCompensator& comp, SectionMask from, SectionMask wanted,
                  double p_set, int64_t now) noexcept;
  bool compensating() const noexcept { return compensator_ && compensator_->active(); }

  ControlLoopConfig cfg_;
  ControllerBank& laws_;
  Supervisor& supervisor_;
  RigIo& io_;
  LoopChannels& ch_;
  control::PressureFilterChain filter_;
  control::SpeedFilter speed_filter_;
  // speed fusion
  void fuse_speed(int64_t now) noexcept;
  control::SpeedFusionBank fusion_;
  control::SpeedFilter fused_filter_;
  control::SpeedFilter fused_late_filter_;  // a late ground source's
  bool ground_late_ = false;                // the last ground frame was late (latency > 0)
  double fused_accel_mps2_ = 0.0;           // â of the set point's filter of the fused speed
  int64_t wheel_stamp_ns_ = -1, ground_stamp_ns_ = -1;
  bool fusion_frame_ = false;  // a wheel or ground frame was new this cycle
  control::WheelCalibrationLearner calib_{};
  // bit 0 dropout, bit 1 disagreement, as the Status shows them
  uint32_t speed_warnings() const noexcept {
    const control::SpeedFusionState& f = fusion_.state();
    const bool on = cfg_.speed_fusion_enabled && f.ground_seen;
    return (on && f.dropout_warning ? 1u : 0u) | (on && f.disagreement ? 2u : 0u);
  }
  uint32_t last_status_speed_ = 0;
  SpeedStatusTrace speed_status_{};
  control::SetpointCalculator setpoint_;
  std::unique_ptr<control::Actuator> actuator_;
  std::unique_ptr<control::SectionChangeCompensator> compensator_;
  std::unique_ptr<control::ValveResponseMonitor> valve_monitor_;  // null: not monitored
  double dt_s_;
  OperatorState op_{};
  CycleResult last_{};
  bool have_pressure_ = false;
  int64_t first_pressure_ns_ = 0;
  double p_raw_ = 0.0;
  double speed_mps_ = 0.0;
  bool have_speed_ = false;
  int64_t speed_stamp_ns_ = -1;  // timestamp of the last speed frame fed to the filter
  double p_set_held_ = 0.0;
  bool was_controlling_ = false;     // the law ran last cycle (else it restarts bumplessly)
  SectionMask sections_cmd_ = 0;        // what the section valves are commanded
  SectionMask sections_wanted_ = 0;     // the latest request the compensation works toward
  bool clamp_resting_ = false;
  double p_true_bar_ = -1.0;
  double v_true_mps_ = std::numeric_limits<double>::quiet_NaN();  // speed fusion diagnosis
  double a_true_mps2_ = std::numeric_limits<double>::quiet_NaN();
  double a_knot_mps2_ = 0.0;  // the true acceleration as of the last knot given to the fusion
  int64_t telemetry_period_ns_, status_period_ns_;
  int64_t next_telemetry_ns_ = 0, next_status_ns_ = 0;
  uint32_t last_status_faults_ = 0;
  SupervisorState last_status_state_ = SupervisorState::Starting;
  control::SetpointStatus last_status_setpoint_ = control::SetpointStatus::NoSpeed;
  CommandResult last_command_{};
  bool command_changed_ = false;
  uint64_t telemetry_dropped_ = 0;
  bool backpressure_ = false;
  GainTrace gains_{};
  ValveMonitorTrace valve_trace_{};
  control::ControlDiagnostics gains_prev_{};
  // loop statistics mirrored into the Status topic
  uint64_t cycles_ = 0, overruns_ = 0, skipped_ = 0, heap_allocations_ = 0;
  double lat_p50_us_ = 0, lat_p99_us_ = 0, lat_max_us_ = 0;
  std::array<SupervisorEvent, Supervisor::kEventCapacity> events_{};
  control::JobTotalsCounter job_totals_;  // job totals, from measured quantities
  // Section valves' timing (section_timing_estimator.hpp) and the hold-back of the last plan
  // of each direction (what a request issued now is expected to wait).
  std::unique_ptr<control::SectionTimingEstimator> timing_;
  int64_t timing_start_ns_ = -1;
  double hold_back_open_s_ = 0.0, hold_back_close_s_ = 0.0;
  // field job: time-tagged commands wait here until T − lead.
  std::unique_ptr<ConfigLeadProvider> config_leads_;
  const LeadProvider* lead_provider_ = nullptr;
  TimedCommandQueue<64> timed_{};
  uint32_t timed_late_ = 0;
  uint32_t timed_received_ = 0;
  double timed_min_margin_s_ = std::numeric_limits<double>::infinity();
  double timed_rate_last_ = -1.0;  // the rate the last queued TargetRateAt moves to
  // field job: the probe's own compensator (plans a change without touching the running move),
  // and a timed section change released too late for its plan (switched at once).
  std::unique_ptr<control::SectionChangeCompensator> probe_compensator_;
  bool direct_sections_ = false;
  int64_t timed_rate_applied_at_ns_ = INT64_MIN;  // T of the last rate applied
};

}  // namespace spray::daemon
