#include "spray/daemon/supervisor.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace spray::daemon {

namespace {

using spray::can::BusState;

constexpr std::size_t idx(FaultId f) { return static_cast<std::size_t>(f); }

// Priority of the faults that decide the state, highest first.
constexpr std::array kSafeFaults{FaultId::OverPressureHard, FaultId::CanBusOff,
                                 FaultId::OverrunStreak};
constexpr std::array kFaultFaults{FaultId::ValveHeartbeatLost, FaultId::ValveNotResponding,
                                  FaultId::PressureStale,
                                  FaultId::PressureInvalid,    FaultId::OverPressure,
                                  FaultId::SpeedStale,         FaultId::SpeedInvalid,
                                  FaultId::SectionMismatch};

[[noreturn]] void bad(std::string_view field, const std::string& why) {
  throw std::invalid_argument(fmt::format("SupervisorConfig.{} {}", field, why));
}

void non_negative(std::string_view field, int64_t v) {
  if (v < 0) bad(field, fmt::format("must be >= 0 ns, got {}", v));
}

void finite(std::string_view field, double v) {
  if (!std::isfinite(v)) bad(field, fmt::format("must be a finite number, got {}", v));
}

}  // namespace

void validate(const SupervisorConfig& c) {
  non_negative("pressure_invalid_ns", c.pressure_invalid_ns);
  non_negative("pressure_close_sections_ns", c.pressure_close_sections_ns);
  non_negative("pressure_clear_ns", c.pressure_clear_ns);
  non_negative("soft_limit_ns", c.soft_limit_ns);
  non_negative("hard_limit_ns", c.hard_limit_ns);
  non_negative("over_pressure_clear_ns", c.over_pressure_clear_ns);
  non_negative("speed_invalid_ns", c.speed_invalid_ns);
  non_negative("speed_hold_ns", c.speed_hold_ns);
  non_negative("speed_clear_ns", c.speed_clear_ns);
  non_negative("valve_heartbeat_clear_ns", c.valve_heartbeat_clear_ns);
  non_negative("section_mismatch_ns", c.section_mismatch_ns);
  non_negative("section_mismatch_clear_ns", c.section_mismatch_clear_ns);
  non_negative("bus_clear_ns", c.bus_clear_ns);
  non_negative("overrun_clear_ns", c.overrun_clear_ns);
  non_negative("valve_not_responding_ns", c.valve_not_responding_ns);
  non_negative("valve_not_responding_clear_ns", c.valve_not_responding_clear_ns);
  non_negative("off_rate_ns", c.off_rate_ns);
  non_negative("off_rate_clear_ns", c.off_rate_clear_ns);
  non_negative("startup_grace_ns", c.startup_grace_ns);
  non_negative("unload_ns", c.unload_ns);
  // Age thresholds: an age of 0 is a fresh frame, so these must be positive.
  if (c.pressure_stale_ns <= 0) bad("pressure_stale_ns", "must be > 0");
  if (c.speed_stale_ns <= 0) bad("speed_stale_ns", "must be > 0");
  if (c.valve_heartbeat_timeout_ns <= 0) bad("valve_heartbeat_timeout_ns", "must be > 0");
  finite("soft_limit_bar", c.soft_limit_bar);
  finite("hard_limit_bar", c.hard_limit_bar);
  finite("relief_release_bar", c.relief_release_bar);
  finite("relief_voltage_v", c.relief_voltage_v);
  finite("speed_min_mps", c.speed_min_mps);
  finite("speed_resume_mps", c.speed_resume_mps);
  finite("off_rate_tolerance_pct", c.off_rate_tolerance_pct);
  if (c.soft_limit_bar <= 0) bad("soft_limit_bar", fmt::format("must be > 0, got {}", c.soft_limit_bar));
  if (c.hard_limit_bar <= c.soft_limit_bar) {
    bad("hard_limit_bar", fmt::format("({}) must be above soft_limit_bar ({})", c.hard_limit_bar,
                                      c.soft_limit_bar));
  }
  if (c.relief_release_bar >= c.soft_limit_bar) {
    bad("relief_release_bar", fmt::format("({}) must be below soft_limit_bar ({})",
                                          c.relief_release_bar, c.soft_limit_bar));
  }
  if (c.relief_voltage_v == 0.0) bad("relief_voltage_v", "must not be 0 (it gives the direction)");
  if (c.speed_min_mps < 0) bad("speed_min_mps", fmt::format("must be >= 0, got {}", c.speed_min_mps));
  if (c.speed_resume_mps < c.speed_min_mps) {
    bad("speed_resume_mps", fmt::format("({}) must be >= speed_min_mps ({})", c.speed_resume_mps,
                                        c.speed_min_mps));
  }
  if (c.section_mismatch_close_ns < c.section_mismatch_ns) {
    bad("section_mismatch_close_ns", "must be >= section_mismatch_ns");
  }
  if (c.overrun_streak_limit < 1) bad("overrun_streak_limit", "must be >= 1");
  if (c.off_rate_tolerance_pct <= 0) {
    bad("off_rate_tolerance_pct", fmt::format("must be > 0, got {}", c.off_rate_tolerance_pct));
  }
}

Supervisor::Supervisor(const SupervisorConfig& config) : config_(config) {
  validate(config_);
  reset();
}

void Supervisor::reset() noexcept {
  decision_ = SupervisorDecision{};
  tracks_ = {};
  counts_ = {};
  transitions_ = 0;
  started_ = false;
  starting_ = true;
  start_ns_ = 0;
  last_good_pressure_ns_ = 0;
  speed_lost_ = false;
  speed_lost_since_ = 0;
  section_escalated_ = false;
  prev_sections_cmd_ = 0;
  unloading_ = false;
  unload_since_ = 0;
  event_head_ = 0;
  event_count_ = 0;
  events_dropped_ = 0;
}

void Supervisor::push(const SupervisorEvent& e) noexcept {
  if (event_count_ == kEventCapacity) {  // overwrite the oldest
    event_head_ = (event_head_ + 1) % kEventCapacity;
    --event_count_;
    ++events_dropped_;
  }
  events_[(event_head_ + event_count_) % kEventCapacity] = e;
  ++event_count_;
}

std::size_t Supervisor::drain_events(std::span<SupervisorEvent> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && event_count_ > 0) {
    out[n++] = events_[event_head_];
    event_head_ = (event_head_ + 1) % kEventCapacity;
    --event_count_;
  }
  return n;
}

void Supervisor::update(FaultId f, Cond c, int64_t detect_ns, int64_t clear_ns, bool latching,
                        const SupervisorInputs& in) noexcept {
  Track& t = track(f);
  const int64_t now = in.now_ns;
  switch (c) {
    case Cond::Present:
      t.absent_run = false;
      t.acknowledged = false;  // an acknowledgement given before the condition came back is void
      if (!t.present_run) {
        t.present_run = true;
        t.present_since = now;
      }
      if (!t.active && now - t.present_since >= detect_ns) {
        t.active = true;
        t.latched = latching;
        ++counts_[idx(f)];
        decision_.active_faults |= fault_bit(f);
        push({SupervisorEvent::Kind::FaultRaised, now, decision_.state, decision_.state, f,
              decision_.active_faults});
      }
      break;
    case Cond::Absent:
      t.present_run = false;
      if (!t.absent_run) {
        t.absent_run = true;
        t.absent_since = now;
      }
      // A latched fault also needs spraying switched off once its condition has gone. The spray
      // off counts whenever it comes after that, also before the clear time has passed and with
      // spraying switched on again meanwhile (an operator's quick off/on).
      if (t.active && t.latched && !in.spray_requested) t.acknowledged = true;
      if (t.active && now - t.absent_since >= clear_ns && !(t.latched && !t.acknowledged)) {
        t.active = false;
        t.latched = false;
        t.acknowledged = false;
        decision_.active_faults &= ~fault_bit(f);
        push({SupervisorEvent::Kind::FaultCleared, now, decision_.state, decision_.state, f,
              decision_.active_faults});
      }
      break;
    case Cond::Unknown:  // cannot judge (e.g. no good pressure): neither detect nor clear
      t.present_run = false;
      t.absent_run = false;
      break;
  }
}

const SupervisorDecision& Supervisor::step(const SupervisorInputs& in) noexcept {
  const SupervisorConfig& c = config_;
  const int64_t now = in.now_ns;
  if (!started_) {
    started_ = true;
    start_ns_ = now;
    last_good_pressure_ns_ = now;
  }

  const bool pressure_fresh = in.pressure_age_ns < c.pressure_stale_ns;
  const bool pressure_good =
      pressure_fresh && in.pressure_valid && std::isfinite(in.pressure_filtered_bar);
  const bool valve_fresh = in.valve_heartbeat_age_ns < c.valve_heartbeat_timeout_ns;
  const bool speed_fresh = in.speed_age_ns < c.speed_stale_ns;
  const bool speed_good = speed_fresh && in.speed_valid && std::isfinite(in.speed_mps);

  if (starting_ && ((pressure_good && valve_fresh) || now - start_ns_ >= c.startup_grace_ns)) {
    starting_ = false;
    last_good_pressure_ns_ = now;
  }
  if (pressure_good) last_good_pressure_ns_ = now - in.pressure_age_ns;

  // Conditions. Input faults are not judged while starting.
  const auto judged = [this](Cond x) { return starting_ ? Cond::Unknown : x; };
  const auto cond = [](bool present) { return present ? Cond::Present : Cond::Absent; };
  const double p = in.pressure_filtered_bar;

  update(FaultId::PressureStale, judged(cond(!pressure_fresh)), 0, c.pressure_clear_ns, false, in);
  update(FaultId::PressureInvalid,
         judged(pressure_fresh ? cond(!pressure_good) : Cond::Unknown), c.pressure_invalid_ns,
         c.pressure_clear_ns, false, in);
  if (prev_sections_cmd_ != 0 && in.sections_cmd_mask == 0) {
    unloading_ = true;
    unload_since_ = now;
  }
  if (in.sections_cmd_mask != 0) unloading_ = false;
  prev_sections_cmd_ = in.sections_cmd_mask;
  const bool unloading = unloading_ && now - unload_since_ < c.unload_ns;
  // While unloading, a high pressure is not judged (the closing caused it); a low one still
  // counts toward clearing.
  const auto over = [&](double limit) {
    if (!pressure_good) return Cond::Unknown;
    if (!(p > limit)) return Cond::Absent;
    return unloading ? Cond::Unknown : Cond::Present;
  };
  update(FaultId::OverPressure, over(c.soft_limit_bar), c.soft_limit_ns, c.over_pressure_clear_ns,
         false, in);
  update(FaultId::OverPressureHard, over(c.hard_limit_bar), c.hard_limit_ns,
         c.over_pressure_clear_ns, true, in);

  update(FaultId::SpeedStale, judged(cond(!speed_fresh)), 0, c.speed_clear_ns, false, in);
  update(FaultId::SpeedInvalid, judged(speed_fresh ? cond(!speed_good) : Cond::Unknown),
         c.speed_invalid_ns, c.speed_clear_ns, false, in);
  {
    // Hysteresis in the value: off below the minimum, on again only at the resume speed.
    const double threshold =
        active(FaultId::SpeedBelowMinimum) ? c.speed_resume_mps : c.speed_min_mps;
    update(FaultId::SpeedBelowMinimum, speed_good ? cond(in.speed_mps < threshold) : Cond::Unknown,
           0, 0, false, in);
  }

  update(FaultId::ValveHeartbeatLost, judged(cond(!valve_fresh)), 0, c.valve_heartbeat_clear_ns,
         false, in);
  const bool per_valve = in.section_deadlines_per_valve;
  const bool mismatch =
      per_valve ? (in.sections_overdue_mask & c.section_monitor_mask) != 0
                : ((in.sections_cmd_mask ^ in.sections_fb_mask) & c.section_monitor_mask) != 0;
  // Per valve, "overdue" already waited its deadline: the close time counts from there on.
  update(FaultId::SectionMismatch, judged(cond(mismatch)), per_valve ? 0 : c.section_mismatch_ns,
         c.section_mismatch_clear_ns, false, in);
  {
    Track& t = track(FaultId::SectionMismatch);
    const int64_t close_after =
        per_valve ? c.section_mismatch_close_ns - c.section_mismatch_ns : c.section_mismatch_close_ns;
    if (!t.active) {
      section_escalated_ = false;
    } else if (t.present_run && now - t.present_since >= close_after) {
      section_escalated_ = true;
      t.latched = true;  // a closed stuck section would otherwise reopen and fail again
    }
  }

  update(FaultId::ValveNotResponding,
         judged(in.valve_response_judged ? cond(in.valve_not_responding) : Cond::Unknown),
         c.valve_not_responding_ns, c.valve_not_responding_clear_ns, true, in);

  update(FaultId::CanBusOff, cond(in.bus_state == BusState::BusOff || in.bus_state == BusState::Down),
         0, c.bus_clear_ns, true, in);
  update(FaultId::CanErrorPassive, cond(in.bus_state == BusState::ErrorPassive), 0,
         c.bus_clear_ns, false, in);
  update(FaultId::OverrunStreak, cond(in.overrun_streak >= c.overrun_streak_limit), 0,
         c.overrun_clear_ns, true, in);
  {
    Cond off_rate = Cond::Absent;
    if (decision_.state == SupervisorState::Spraying && in.target_rate_lpha > 0) {
      const double tolerance = c.off_rate_tolerance_pct / 100.0 * in.target_rate_lpha;
      off_rate = cond(!(std::fabs(in.applied_rate_lpha - in.target_rate_lpha) <= tolerance));
    }
    update(FaultId::OffRate, judged(off_rate), c.off_rate_ns, c.off_rate_clear_ns, false, in);
  }
  // Speed fusion's warnings: alarms only (in neither kSafeFaults nor kFaultFaults), timed by it.
  update(FaultId::SpeedGroundDropout, judged(cond(in.speed_ground_dropout)), 0, 0, false, in);
  update(FaultId::SpeedSourcesDisagree, judged(cond(in.speed_sources_disagree)), 0, 0, false, in);

  // Speed lost: hold the last set point for speed_hold_ns, then stop.
  const bool speed_fault = active(FaultId::SpeedStale) || active(FaultId::SpeedInvalid);
  if (speed_fault && !speed_lost_) {
    speed_lost_ = true;
    speed_lost_since_ = now;
  }
  if (!speed_fault) speed_lost_ = false;
  const bool speed_stop = speed_lost_ && now - speed_lost_since_ >= c.speed_hold_ns;

  // Faults that decide the state this cycle (the rest of the active ones are alarms).
  uint32_t deciding = 0;
  for (FaultId f : kSafeFaults) {
    if (active(f)) deciding |= fault_bit(f);
  }
  const uint32_t safe_bits = deciding;
  for (FaultId f : {FaultId::ValveHeartbeatLost, FaultId::ValveNotResponding,
                    FaultId::PressureStale, FaultId::PressureInvalid, FaultId::OverPressure}) {
    if (active(f)) deciding |= fault_bit(f);
  }
  if (speed_stop) deciding |= decision_.active_faults & (fault_bit(FaultId::SpeedStale) |
                                                        fault_bit(FaultId::SpeedInvalid));
  if (section_escalated_) deciding |= fault_bit(FaultId::SectionMismatch);
  const uint32_t fault_bits = deciding & ~safe_bits;
  const bool slow = active(FaultId::SpeedBelowMinimum);
  if (slow) deciding |= fault_bit(FaultId::SpeedBelowMinimum);

  SupervisorState next = SupervisorState::Spraying;
  FaultId cause = FaultId::Count;
  const auto first_of = [&](auto const& list, uint32_t bits) {
    for (FaultId f : list) {
      if ((bits & fault_bit(f)) != 0) return f;
    }
    return FaultId::Count;
  };
  if (safe_bits != 0) {
    next = SupervisorState::Safe;
    cause = first_of(kSafeFaults, safe_bits);
  } else if (starting_) {
    next = SupervisorState::Starting;
  } else if (fault_bits != 0) {
    next = SupervisorState::Fault;
    cause = first_of(kFaultFaults, fault_bits);
  } else if (!in.spray_requested) {
    next = SupervisorState::Stopped;
  } else if (slow) {
    next = SupervisorState::Holding;
    cause = FaultId::SpeedBelowMinimum;
  }

  // Reactions: each active fault adds its own; the strongest wins.
  // Fault alone does not close the sections: each fault's reaction says whether it does.
  bool close = next != SupervisorState::Spraying && next != SupervisorState::Fault;
  bool stop = false;
  bool relief = false;
  bool hold = false;
  if (active(FaultId::PressureStale) || active(FaultId::PressureInvalid)) {
    stop = true;
    if (now - last_good_pressure_ns_ >= c.pressure_close_sections_ns) close = true;
  }
  if (active(FaultId::OverPressure) || active(FaultId::OverPressureHard)) {
    // Drive toward relief while still high, then hold: no overshoot into low pressure.
    if (pressure_good && p > c.relief_release_bar) relief = true; else stop = true;
    if (active(FaultId::OverPressureHard)) close = true;
  }
  if (speed_fault) {
    hold = true;
    if (speed_stop) close = stop = true;
  }
  if (active(FaultId::ValveHeartbeatLost) || active(FaultId::CanBusOff) ||
      active(FaultId::OverrunStreak)) {
    close = stop = true;
  }
  if (section_escalated_) close = true;
  if (unloading && (stop || next != SupervisorState::Spraying)) {
    // The sections were just closed and nothing regulates: unload the pump.
    relief = pressure_good ? p > c.relief_release_bar : true;
    if (!relief) stop = true;
  }
  if (active(FaultId::ValveNotResponding)) {
    // A valve that does not move cannot relieve either: no drive into its stalled motor. The
    // check valve and over_pressure_hard's closing remain.
    relief = false;
    stop = true;
  }

  SupervisorDecision& d = decision_;
  d.drive_to_relief = relief;
  d.relief_voltage_v = relief ? c.relief_voltage_v : 0.0;
  d.allow_control = !relief && !stop && next == SupervisorState::Spraying;
  d.motor_stop = !relief && !d.allow_control;
  d.close_sections = close;
  d.hold_setpoint = hold;
  d.alarms = d.active_faults & ~deciding;
  d.cause = cause;
  if (next != d.state) {
    push({SupervisorEvent::Kind::StateChange, now, d.state, next, cause, d.active_faults});
    ++transitions_;
    d.state = next;
  }
  return d;
}

// ---------------------------------------------------------------------------------------------

namespace {
using C = SupervisorConfig;
using S = SupervisorState;
constexpr std::array<FaultTableRow, kFaultCount> kTable{{
    {FaultId::PressureStale, "no pressure frame for pressure_stale", &C::pressure_stale_ns,
     &C::pressure_clear_ns,
     "hold the valve (motor stop); after pressure_close_sections without good pressure also "
     "close the sections",
     S::Fault, false},
    {FaultId::PressureInvalid, "pressure frames rejected (NaN, range, error) for the deadline",
     &C::pressure_invalid_ns, &C::pressure_clear_ns, "as pressure_stale", S::Fault, false},
    {FaultId::OverPressure, "filtered p > soft_limit_bar for the deadline", &C::soft_limit_ns,
     &C::over_pressure_clear_ns,
     "drive toward relief at relief_voltage_v until p < relief_release_bar, then hold",
     S::Fault, false},
    {FaultId::OverPressureHard, "filtered p > hard_limit_bar for the deadline", &C::hard_limit_ns,
     &C::over_pressure_clear_ns, "relief as over_pressure, and close the sections", S::Safe,
     true},
    {FaultId::SpeedStale, "no speed message from the configured source address for speed_stale",
     &C::speed_stale_ns,
     &C::speed_clear_ns,
     "hold the last set point for speed_hold, then stop spraying (sections closed, motor stop)",
     S::Fault, false},
    {FaultId::SpeedInvalid, "speed messages invalid (error, not available) for the deadline",
     &C::speed_invalid_ns, &C::speed_clear_ns, "as speed_stale", S::Fault, false},
    {FaultId::SpeedBelowMinimum, "speed < speed_min_mps; on again at >= speed_resume_mps",
     nullptr, nullptr, "sections off, valve held (not a failure)", S::Holding, false},
    {FaultId::ValveHeartbeatLost, "no valve heartbeat for the deadline",
     &C::valve_heartbeat_timeout_ns, &C::valve_heartbeat_clear_ns,
     "close the sections, motor stop (cannot control)", S::Fault, false},
    {FaultId::SectionMismatch, "section feedback != command for the deadline",
     &C::section_mismatch_ns, &C::section_mismatch_clear_ns,
     "alarm; at section_mismatch_close close the sections and latch", S::Fault, false},
    {FaultId::CanBusOff, "bus state BusOff or Down", nullptr, &C::bus_clear_ns,
     "motor stop, close the sections", S::Safe, true},
    {FaultId::CanErrorPassive, "bus state ErrorPassive", nullptr, &C::bus_clear_ns,
     "alarm only", S::Spraying, false},
    {FaultId::OverrunStreak, "overrun_streak_limit consecutive overruns", nullptr,
     &C::overrun_clear_ns, "motor stop, close the sections", S::Safe, true},
    {FaultId::OffRate, "abs(applied - target) > off_rate_tolerance_pct of target while spraying",
     &C::off_rate_ns, &C::off_rate_clear_ns, "alarm only", S::Spraying, false},
    {FaultId::ValveNotResponding,
     "driven, and the pressure does not follow: a window's commands guarantee > min_travel_deg "
     "of travel, the map's angle moved < min_response_pct of it ([valve_monitor], Rig A only)",
     &C::valve_not_responding_ns, &C::valve_not_responding_clear_ns,
     "motor stop (no law, feed-forward or relief drive); sections as they are; alarm",
     S::Fault, true},
    // speed fusion (docs/speed.md): warnings, timed by [speed_fusion]
    {FaultId::SpeedGroundDropout,
     "a fused ground speed (radar, GNSS) silent or not available for [speed_fusion] dropout_warn_s",
     nullptr, nullptr,
     "warning only: the speed carries on from the wheel and the last slip, its sigma growing",
     S::Spraying, false},
    {FaultId::SpeedSourcesDisagree,
     "wheel / ground beyond [speed_fusion] disagreement_pct of the slip estimate for "
     "disagreement_confirm_s; clears after disagreement_clear_s of agreement",
     nullptr, nullptr, "warning only: the wheel is left out, the rate follows the ground speed",
     S::Spraying, false},
}};
}  // namespace

std::span<const FaultTableRow> supervisor_fault_table() noexcept { return kTable; }

std::string supervisor_fault_table_markdown(const SupervisorConfig& config) {
  const auto ms = [&](int64_t SupervisorConfig::*field) -> std::string {
    if (field == nullptr) return "immediate";
    return fmt::format("{} ms", static_cast<double>(config.*field) / 1e6);
  };
  std::string out =
      "| fault | detection | deadline | clears after | reaction | state | latching |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const auto& r : kTable) {
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", to_string(r.fault), r.detection,
                       ms(r.deadline_ns), ms(r.clear_ns), r.reaction,
                       r.state == S::Spraying ? "unchanged" : to_string(r.state),
                       r.latching ? "yes" : "no");
  }
  return out;
}

}  // namespace spray::daemon
