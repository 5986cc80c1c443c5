#include "spray/daemon/control_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

namespace spray::daemon {
namespace {

// Two section masks for T this close are for the same T (field::SectionPlanner's one instant).
constexpr int64_t kSameTNs = 100'000;

static_assert(kFaultCount <= 16, "RigStatus FaultBits (config/rig-*.dbc) carries 16 fault bits");

template <std::size_t N>
void copy_name(std::array<char, N>& out, std::string_view in) noexcept {
  const std::size_t n = std::min(in.size(), N - 1);
  std::memcpy(out.data(), in.data(), n);
  out[n] = '\0';
}

CommandResult result(uint32_t seq, bool ok, std::string_view reason) noexcept {
  CommandResult r{};
  r.sequence = seq;
  r.accepted = ok;
  copy_name(r.reason, reason);
  return r;
}

SectionMask all_sections(const std::vector<int>& nozzles_per_section) noexcept {
  return all_sections_mask(static_cast<int>(std::min<std::size_t>(nozzles_per_section.size(), kMaxSections)));
}

int open_nozzles(SectionMask mask, const std::vector<int>& nozzles_per_section) noexcept {
  int n = 0;
  for (std::size_t i = 0; i < nozzles_per_section.size() && i < static_cast<std::size_t>(kMaxSections); ++i)
    if ((mask >> i) & 1u) n += nozzles_per_section[i];
  return n;
}

}  // namespace

std::unique_ptr<control::Actuator> make_actuator(const ControlLoopConfig& c) {
  if (c.actuator == ActuatorKind::TimeProportioning)
    return std::make_unique<control::TimeProportioningActuator>(c.time_proportioning);
  return std::make_unique<control::MotorVoltageActuator>(c.motor, c.motion);
}

std::unique_ptr<control::SectionChangeCompensator> make_section_compensator(
    const ControlLoopConfig& c) {
  if (!c.compensation.enabled) return nullptr;
  std::unique_ptr<control::ValvePositionModel> model;
  if (c.compensation_uses_aperture_map)
    model = std::make_unique<control::ApertureMapModel>(c.compensation_aperture_map,
                                                        c.compensation_balance);
  else
    model = std::make_unique<control::AngleMapModel>(c.compensation_angle_map, c.compensation_balance);
  // The filters' lag behind a ramp (low-frequency group delay): the 2nd-order Butterworth's
  // √2/ω_c or the first order's 1/ω_c, and each notch's 1/(Q·ω_0).
  control::SectionCompensationParams cp = c.compensation;
  const control::PressureFilterParams& f = c.filters;
  constexpr double kTwoPi = 6.283185307179586;
  cp.filter_lag_s = 0.0;
  if (f.lowpass_hz > 0.0)
    cp.filter_lag_s += (f.lowpass_order == control::LowPassOrder::SecondButterworth ? std::sqrt(2.0) : 1.0) /
                       (kTwoPi * f.lowpass_hz);
  if (f.notch_hz > 0.0 && f.notch_q > 0.0)
    for (int k = 1; k <= f.notch_harmonics; ++k) cp.filter_lag_s += 1.0 / (f.notch_q * kTwoPi * k * f.notch_hz);
  // Instant plans learn the return valve's delay from the pressure's onset: the filters' own
  // response to a unit ramp says when a move shows (Rig A's angle map only).
  cp.learn_delay = cp.learn_delay && !c.compensation_uses_aperture_map;
  if (cp.learn_delay) {
    control::PressureFilterChain chain(f);
    chain.reset(0.0);
    cp.filter_dt_s = 1.0 / f.sample_rate_hz;
    cp.feedback_period_s = c.section_timing.feedback_period_s;
    for (std::size_t i = 0; i < cp.filter_ramp_response.size(); ++i)
      cp.filter_ramp_response[i] = chain.step(static_cast<double>(i + 1) * cp.filter_dt_s);
  }
  return std::make_unique<control::SectionChangeCompensator>(cp, std::move(model));
}

namespace {
control::JobTotalsConfig job_totals_config(const control::NozzleModel& nozzle, double spacing_m) {
  control::JobTotalsConfig c;
  c.nozzle = nozzle;
  c.spacing_m = spacing_m;
  return c;
}
}  // namespace

ControlLoop::ControlLoop(const ControlLoopConfig& config, ControllerBank& laws,
                         Supervisor& supervisor, RigIo& io, LoopChannels& channels)
    : cfg_(config),
      laws_(laws),
      supervisor_(supervisor),
      io_(io),
      ch_(channels),
      filter_(config.filters),
      speed_filter_(config.speed_filter),
      fusion_(config.speed_fusion),
      fused_filter_(config.fused_speed_filter),
      fused_late_filter_(config.fused_late_speed_filter),
      setpoint_(config.setpoint),
      actuator_(make_actuator(config)),
      compensator_(make_section_compensator(config)),
      valve_monitor_(config.valve_monitor_enabled
                         ? std::make_unique<control::ValveResponseMonitor>(config.valve_monitor,
                                                                           1.0 / config.rate_hz)
                         : nullptr),
      dt_s_(1.0 / config.rate_hz),
      telemetry_period_ns_(static_cast<int64_t>(1e9 / std::max(config.telemetry_rate_hz, 1e-3))),
      status_period_ns_(static_cast<int64_t>(1e9 / std::max(config.status_rate_hz, 1e-3))),
      job_totals_(job_totals_config(setpoint_.nozzle(), config.setpoint.spacing_m)) {
  op_.spray_on = config.spray_on_at_start;
  op_.target_rate_lpha = config.target_rate_lpha;
  op_.sections_mask = all_sections(config.nozzles_per_section);
  last_command_ = result(0, true, "no command yet");
  valve_trace_.enabled = valve_monitor_ != nullptr;
  // field job: until the loop itself reports its lead, estimate it from the configuration.
  ConfigLeadParams lp;
  lp.compensation = compensator_ != nullptr;
  lp.max_lead_s = config.compensation.max_lead_s;
  lp.section_switch_s = config.compensation.section_switch_s;
  lp.delay_raise_s = config.compensation.delay_raise_s;
  lp.delay_lower_s = config.compensation.delay_lower_s;
  lp.has_angle_map = config.actuator == ActuatorKind::MotorVoltage && !config.compensation_uses_aperture_map;
  lp.map = config.compensation_angle_map;
  lp.balance = config.compensation_balance;
  lp.full_drive_deg_per_s = config.motion.k_m_deg_per_vs *
                            std::max(0.0, config.motion.feedforward_voltage_v - config.motion.c0_v);
  config_leads_ = std::make_unique<ConfigLeadProvider>(lp, setpoint_);
  probe_compensator_ = make_section_compensator(config);
  lead_provider_ = config_leads_.get();
  if (config.section_timing_enabled)
    timing_ = std::make_unique<control::SectionTimingEstimator>(
        config.section_timing, static_cast<int>(std::min<std::size_t>(config.nozzles_per_section.size(),
                                                                       control::kMaxTimedSections)));
}

double ControlLoop::section_lead_s(int section, bool opening) const noexcept {
  if (!timing_ || section < 0 || section >= timing_->sections()) return 0.0;
  const bool planned = compensator_ != nullptr && cfg_.compensation.enabled;
  const double hold = planned ? (opening ? hold_back_open_s_ : hold_back_close_s_) : 0.0;
  return hold + timing_->half_travel_s(section, opening);
}

double ControlLoop::section_lead_max_s(bool opening) const noexcept {
  double m = 0.0;
  const int n = timing_ ? timing_->sections() : 0;
  for (int i = 0; i < n; ++i) m = std::max(m, section_lead_s(i, opening));
  return m;
}

SectionMask ControlLoop::valid_sections_mask() const noexcept {
  return all_sections(cfg_.nozzles_per_section);
}

CommandResult ControlLoop::apply(const OperatorCommand& cmd) noexcept {
  using K = OperatorCommand::Kind;
  CommandResult r = result(cmd.sequence, true, "ok");
  switch (cmd.kind) {
    case K::TargetRate:
      if (!std::isfinite(cmd.value) || cmd.value < cfg_.limits.min_rate_lpha ||
          cmd.value > cfg_.limits.max_rate_lpha) {
        r = result(cmd.sequence, false, "target rate outside the configured limits");
        break;
      }
      op_.target_rate_lpha = cmd.value;
      op_.manual = false;
      break;
    case K::AutoRate:
      op_.manual = false;
      break;
    case K::SprayOnOff:
      op_.spray_on = cmd.value != 0.0;
      break;
    case K::ManualPressure:
      if (!std::isfinite(cmd.value) || cmd.value < cfg_.limits.min_manual_bar ||
          cmd.value > cfg_.limits.max_manual_bar) {
        r = result(cmd.sequence, false, "manual pressure outside the configured limits");
        break;
      }
      op_.manual = true;
      op_.manual_pressure_bar = cmd.value;
      break;
    case K::Sections:
      if ((cmd.sections_mask & ~valid_sections_mask()) != 0u) {
        r = result(cmd.sequence, false, "sections mask names sections this boom does not have");
        break;
      }
      op_.sections_mask = cmd.sections_mask;
      break;
    case K::SectionsAt:  // field job: queued, applied as Sections at T − lead
    case K::TargetRateAt: {
      const bool sections = cmd.kind == K::SectionsAt;
      if (sections && (cmd.sections_mask & ~valid_sections_mask()) != 0u) {
        r = result(cmd.sequence, false, "sections mask names sections this boom does not have");
        break;
      }
      if (!sections && (!std::isfinite(cmd.value) || cmd.value < cfg_.limits.min_rate_lpha ||
                        cmd.value > cfg_.limits.max_rate_lpha)) {
        r = result(cmd.sequence, false, "target rate outside the configured limits");
        break;
      }
      TimedCommand t{};
      t.kind = sections ? TimedCommand::Kind::Sections : TimedCommand::Kind::TargetRate;
      t.at_ns = cmd.at_ns;
      t.mask = cmd.sections_mask;
      t.rate_lpha = cmd.value;
      t.sequence = cmd.sequence;
      double lead_s = 0.0;
      if (sections) {
        lead_s = lead_provider_->section_lead_s(op_.sections_mask, cmd.sections_mask);
      } else {
        const double from = timed_rate_last_ > 0.0 ? timed_rate_last_ : op_.target_rate_lpha;
        lead_s = lead_provider_->rate_lead_s(from, cmd.value, last_.speed_for_setpoint_mps,
                                             open_nozzles(sections_cmd_, cfg_.nozzles_per_section));
      }
      const auto lead_ns = static_cast<int64_t>(lead_s * 1e9);
      // A mask for a T already queued replaces it: the planner re-sends a later mask that an
      // earlier-landing switch made stale (field::PlanOutput).
      if (sections) timed_.erase_at(TimedCommand::Kind::Sections, cmd.at_ns, kSameTNs);
      if (!timed_.push(t, lead_ns)) {
        r = result(cmd.sequence, false, "time-tagged command queue full");
        break;
      }
      if (!sections) timed_rate_last_ = cmd.value;
      const int64_t margin_ns = cmd.at_ns - lead_ns - last_.t_ns;  // time to spare at receipt
      if (margin_ns < 0) ++timed_late_;  // applied at once, late for its T
      ++timed_received_;
      timed_min_margin_s_ = std::min(timed_min_margin_s_, static_cast<double>(margin_ns) * 1e-9);
      break;
    }
    case K::SelectController: {
      const std::size_t len = ::strnlen(cmd.controller.data(), cmd.controller.size());
      const std::string_view name(cmd.controller.data(), len);
      const std::size_t before = laws_.active_index();
      if (const std::string_view why = laws_.select(name); !why.empty()) {
        r = result(cmd.sequence, false, why);
        break;
      }
      if (laws_.active_index() != before) was_controlling_ = false;  // bumpless restart
      break;
    }
  }
  last_command_ = r;
  command_changed_ = true;
  return r;
}

void ControlLoop::set_loop_stats(const CycleScheduler& sched, uint64_t heap_allocations) noexcept {
  cycles_ = sched.cycles();
  overruns_ = sched.overruns();
  skipped_ = sched.skipped();
  heap_allocations_ = heap_allocations;
  // Percentiles scan the histogram: only when a status is due soon enough to matter.
  if (cycles_ % 100 == 0) {
    const auto& h = sched.wake_latency();
    lat_p50_us_ = static_cast<double>(h.percentile_ns(0.5)) * 1e-3;
    lat_p99_us_ = static_cast<double>(h.percentile_ns(0.99)) * 1e-3;
    lat_max_us_ = static_cast<double>(h.max_ns()) * 1e-3;
  }
}

void ControlLoop::fuse_speed(int64_t now) noexcept {
  const can::GroundSpeed& gs = io_.speed();
  const auto wheel = gs.fresh_from(can::SpeedSource::WheelBased, now);
  control::WheelSpeedMeasurement w{};
  const bool w_new = wheel && wheel->timestamp_ns != wheel_stamp_ns_;
  if (w_new) {
    wheel_stamp_ns_ = wheel->timestamp_ns;
    w = {std::fabs(wheel->speed_mps), wheel->timestamp_ns, true};
  }
  // Ground: the radar PGN, else the machine selected speed when its source is ground-based,
  // navigation-based or blended (ISO 11783-7: 1, 2, 3), not the wheel (0) or n/a (7).
  control::GroundSpeedMeasurement g{};
  auto ground = gs.fresh_from(can::SpeedSource::GroundBased, now);
  double latency = cfg_.ground_based_latency_s;
  control::GroundSpeedSourceKind kind = control::GroundSpeedSourceKind::Radar;
  if (!ground) {
    ground = gs.fresh_from(can::SpeedSource::MachineSelected, now);
    if (ground && !(ground->selected_source >= 1 && ground->selected_source <= 3)) ground.reset();
    latency = cfg_.machine_selected_latency_s;
    kind = ground && ground->selected_source == 2 ? control::GroundSpeedSourceKind::Gnss
                                                   : control::GroundSpeedSourceKind::MachineSelected;
  }
  const bool g_new = ground && ground->timestamp_ns != ground_stamp_ns_;
  if (g_new) {
    ground_stamp_ns_ = ground->timestamp_ns;
    const double sigma = ground->source == can::SpeedSource::MachineSelected
                             ? cfg_.machine_selected_sigma_mps
                             : 0.0;  // radar: speed_fusion.ground_sigma_pct of the speed
    g = {std::fabs(ground->speed_mps), ground->timestamp_ns, latency, sigma, kind, true};
    ground_late_ = latency > 0.0;
  }
  fusion_frame_ = w_new || g_new;
  // Diagnosis: the simulated profile's knots (a jump of its acceleration) told to the fusion.
  if (cfg_.speed_truth == ControlLoopConfig::SpeedTruth::Knots && std::isfinite(a_true_mps2_) &&
      std::fabs(a_true_mps2_ - a_knot_mps2_) > 0.05) {
    fusion_.open_acceleration(now, 1.0);
    a_knot_mps2_ = a_true_mps2_;
  }
  fusion_.update(dt_s_, w_new ? &w : nullptr, g_new ? &g : nullptr);
  // Raw wheel distance against ground distance (the calibration factor, no slip assumed). The
  // wheel as it was when the ground speed was measured: a GNSS speed is `latency` old.
  double wheel_then = 0.0;
  const bool wheel_then_ok =
      wheel.has_value() &&
      fusion_.wheel_at(now - static_cast<int64_t>(std::llround(latency * 1e9)), wheel_then);
  // Its acceleration gate on the set point's filter of the fused speed (last cycle's): the
  // fusion's own â opens on each manoeuvre and would cut the run into pieces.
  calib_.add(dt_s_, wheel_then, wheel_then_ok, ground ? ground->speed_mps : 0.0, ground.has_value(),
             fused_accel_mps2_);
}

void ControlLoop::cycle(const CycleTick& tick, uint32_t overrun_streak) noexcept {
  const int64_t now = tick.woke_ns;
  ch_.loop_alive.fetch_add(1, std::memory_order_relaxed);

  // Commands handed over by the io thread (already range-checked there, checked again here).
  OperatorCommand cmd{};
  while (ch_.commands.try_dequeue(cmd)) {
    // field job: a section turned off by hand stays off over time-tagged masks already queued.
    if (cmd.kind == OperatorCommand::Kind::Sections && (cmd.sections_mask & ~valid_sections_mask()) == 0u)
      timed_.switch_off_sections(op_.sections_mask & ~cmd.sections_mask);
    const CommandResult r = apply(cmd);
    ch_.results.try_enqueue(r);
  }
  // field job: time-tagged commands whose T − lead has come. A section change is taken out at the
  // provider's lead, then held until T − (the hold-back the section-change compensation plans for
  // it, from the mask before it, + half the valves' travel), so the valves pass half travel at T;
  // the plan is made again each time it comes due (the state may have moved). It waits for an
  // earlier change still held back (a new request would re-plan and delay that one) and keeps
  // the order of T; a change left too little time for its plan switches at T − half travel.
  const auto half_cycle_ns = static_cast<int64_t>(dt_s_ * 0.5e9);
  for (TimedCommand t{}; timed_.pop_due(now, t);) {
    if (t.kind == TimedCommand::Kind::Sections) {
      const SectionMask from = timed_.latest_mask_before(t.kind, t.at_ns, sections_wanted_);
      const double half = half_travel_s(from, t.mask);
      int64_t release = t.at_ns - static_cast<int64_t>((probe_section_lead_s(from, t.mask) + half) * 1e9);
      // Too late for its plan: switched at T without a move of its own where the valve standing
      // still keeps the pressure under the compensation's ceiling, else planned now (late).
      t.direct = release < now - half_cycle_ns && direct_switch_safe(from, t.mask);
      if (t.direct) release = t.at_ns - static_cast<int64_t>(half * 1e9);
      release = std::max(release, timed_.latest_release_before(t.kind, t.at_ns));
      int64_t wait = release > now + half_cycle_ns ? release : INT64_MIN;
      if (wait == INT64_MIN && compensating() && sections_cmd_ != sections_wanted_)
        wait = static_cast<int64_t>((compensator_->plan().t_request_s + compensator_->plan().lead_s) * 1e9);
      if (wait == INT64_MIN) {
        const int64_t first = timed_.earliest_release_before(t.kind, t.at_ns);
        if (first != INT64_MAX) wait = first;
      }
      if (wait != INT64_MIN) {
        timed_.push(t, t.at_ns - std::max(wait, now + 2 * half_cycle_ns));  // room: just taken out
        continue;
      }
      direct_sections_ = t.direct;
    } else {
      // A rate due earlier whose (shorter) lead released it after a later one: superseded.
      if (t.at_ns < timed_rate_applied_at_ns_) continue;
      timed_rate_applied_at_ns_ = t.at_ns;
    }
    OperatorCommand c{};
    c.kind = t.kind == TimedCommand::Kind::Sections ? OperatorCommand::Kind::Sections
                                                    : OperatorCommand::Kind::TargetRate;
    c.sections_mask = t.mask;
    c.value = t.rate_lpha;
    c.sequence = t.sequence;
    apply(c);
  }
  CommandResult refused{};
  while (ch_.rejected.try_dequeue(refused)) {
    last_command_ = refused;
    command_changed_ = true;
  }

  // 1. Bus.
  const RigInputs& in = io_.poll(now);
  if (in.pressure_new) {
    if (!have_pressure_) {
      filter_.reset(in.pressure_bar);
      first_pressure_ns_ = now;
    }
    p_raw_ = in.pressure_bar;
    have_pressure_ = true;
  }
  // The filter runs at the loop rate; a missing sample is held (zero-order hold) meanwhile.
  const double p_filt = have_pressure_ ? filter_.step(p_raw_) : 0.0;
  // in.speed is the latest non-stale sample, present every cycle: a new frame has a new stamp.
  bool speed_frame = false;
  if (in.speed) {
    speed_mps_ = in.speed->speed_mps;
    have_speed_ = true;
    speed_frame = in.speed->timestamp_ns != speed_stamp_ns_;
    speed_stamp_ns_ = in.speed->timestamp_ns;
  }
  if (cfg_.speed_fusion_enabled) fuse_speed(now);
  const bool fused = cfg_.speed_fusion_enabled && fusion_.state().ground_seen;
  double v_est = 0.0;
  if (fused) {
    // Direction from the selected frame; the fused magnitude.
    const double sign = speed_mps_ < 0.0 ? -1.0 : 1.0;
    control::SpeedFilter& f = ground_late_ ? fused_late_filter_ : fused_filter_;
    double lead_accel =
        cfg_.fused_lead_on_fusion_accel ? sign * fusion_.state().accel_mps2 : control::kNaN;
    double v_in = sign * fusion_.state().speed_mps;
    using Truth = ControlLoopConfig::SpeedTruth;  // a diagnosis in simulation (NaN: not simulated)
    if (cfg_.speed_truth == Truth::LeadAccel && std::isfinite(a_true_mps2_)) lead_accel = sign * a_true_mps2_;
    if (cfg_.speed_truth == Truth::Speed && std::isfinite(v_true_mps_)) v_in = sign * v_true_mps_;
    const control::SpeedEstimate e = f.update(v_in, dt_s_, control::kNaN, fusion_frame_, lead_accel);
    v_est = e.speed_mps;
    fused_accel_mps2_ = e.accel_mps2;
  } else if (have_speed_) {
    const double cal = cfg_.speed_fusion.wheel_calibration;  // 1 unless learnt: x / 1 == x
    v_est = speed_filter_.update(speed_mps_ / cal, dt_s_, control::kNaN, speed_frame).speed_mps;
  }

  // 2. Set point: from rate and filtered speed (000 eq. 1), or manual.
  control::SetpointResult sp{};
  if (op_.manual) {
    sp.p_set_bar = std::clamp(op_.manual_pressure_bar, cfg_.limits.min_manual_bar,
                              cfg_.limits.max_manual_bar);
    sp.p_raw_bar = sp.p_set_bar;
    sp.status = control::SetpointStatus::Ok;
  } else {
    sp = setpoint_.compute(op_.target_rate_lpha, v_est);
  }
  const double applied_rate = setpoint_.applied_rate_lpha(p_filt, v_est);

  // 3. Supervisor. The valve's response to what the node drove it with last cycle, at the nozzle
  // count those sections gave.
  control::ValveResponseStatus valve{};
  if (valve_monitor_) {
    const bool good = have_pressure_ && in.pressure_valid &&
                      in.pressure_age_ns < supervisor_.config().pressure_stale_ns;
    valve = valve_monitor_->step(last_.valve_enabled ? last_.valve_cmd_v : 0.0,
                                 good ? p_filt : control::kNaN,
                                 open_nozzles(sections_cmd_, cfg_.nozzles_per_section));
    ValveMonitorTrace& t = valve_trace_;
    ++t.cycles;
    if (valve.response != control::ValveResponse::NotJudged) ++t.judged;
    if (valve.commanded_deg != 0.0) ++t.driven;
    t.max_commanded_deg = std::max(t.max_commanded_deg, std::fabs(valve.commanded_deg));
    if (valve.response == control::ValveResponse::NotResponding) {
      ++t.not_responding;
      t.longest_not_responding = std::max(t.longest_not_responding, ++t.current_run);
    } else {
      t.current_run = 0;  // as the supervisor's deadline counts: a run of "not responding"
    }
  }
  const SectionMask sections_fb = in.sections_fb_mask;
  // Job totals from what was measured: the nozzles the section feedback says are open, the
  // transducer pressure while fresh and valid, the speed frame while valid.
  const bool pressure_ok = have_pressure_ && in.pressure_valid &&
                           in.pressure_age_ns < supervisor_.config().pressure_stale_ns;
  job_totals_.step(dt_s_, pressure_ok ? p_filt : control::kNaN,
                   in.speed_valid && have_speed_ ? speed_mps_ : control::kNaN,
                   open_nozzles(sections_fb, cfg_.nozzles_per_section));
  // The section valves' timing is observed once the first feedback frames can have arrived
  // (the feedback reads 0 before).
  constexpr int64_t kTimingWarmupNs = 200'000'000;
  if (timing_ && timing_start_ns_ < 0) timing_start_ns_ = now;
  const bool timing_on = timing_ && now - timing_start_ns_ >= kTimingWarmupNs;
  if (timing_on) timing_->feedback(static_cast<double>(now) * 1e-9, sections_fb);
  SupervisorInputs si{};
  si.now_ns = now;
  si.pressure_valid = in.pressure_valid;
  si.pressure_age_ns = in.pressure_age_ns;
  si.pressure_filtered_bar = p_filt;
  si.speed_valid = in.speed_valid;
  si.speed_age_ns = in.speed_age_ns;
  si.speed_mps = v_est;
  si.valve_heartbeat_age_ns = in.valve_heartbeat_age_ns;
  si.sections_cmd_mask = last_.sections_cmd_mask;
  si.sections_fb_mask = sections_fb;
  if (timing_on) {
    si.section_deadlines_per_valve = true;  // each valve against its own measured time
    si.sections_overdue_mask = timing_->overdue();
  }
  si.bus_state = in.bus_state;
  si.overrun_streak = overrun_streak;
  si.applied_rate_lpha = op_.manual ? 0.0 : applied_rate;
  si.target_rate_lpha = op_.manual ? 0.0 : op_.target_rate_lpha;
  si.spray_requested = op_.spray_on;
  si.valve_response_judged = valve.response != control::ValveResponse::NotJudged;
  si.valve_not_responding = valve.response == control::ValveResponse::NotResponding;
  // speed fusion's warnings (as on Status)
  const bool fusion_on = cfg_.speed_fusion_enabled && fusion_.state().ground_seen;
  si.speed_ground_dropout = fusion_on && fusion_.state().dropout_warning;
  si.speed_sources_disagree = fusion_on && fusion_.state().disagreement;
  const SupervisorDecision& d = supervisor_.step(si);

  double p_set = sp.p_set_bar;
  if (d.hold_setpoint) p_set = p_set_held_;
  else p_set_held_ = p_set;

  // 4. Sections, law and actuator: one demand to the actuator a cycle.
  const SectionMask wanted =
      d.close_sections || !op_.spray_on ? SectionMask{0} : (op_.sections_mask & valid_sections_mask());
  const bool law_may_run = d.allow_control && have_pressure_ &&
                           now - first_pressure_ns_ >= cfg_.filter_warmup_ns;
  schedule_sections(wanted, law_may_run, p_set, now);
  control::CompensationStep comp{};
  if (compensating()) {
    // Every changed section at its end (end-position feedback): the valve may finish its move.
    if (timing_ && sections_cmd_ == sections_wanted_ &&
        ((sections_fb ^ sections_cmd_) & valid_sections_mask()) == 0u)
      compensator_->sections_settled(static_cast<double>(now) * 1e-9);
    comp = compensator_->step(static_cast<double>(now) * 1e-9, pressure_ok ? p_filt : control::kNaN);
    // The section ramp's onset in the pressure: the valves' dead time (section_timing_estimator).
    if (const auto& o = compensator_->onset_sample(); timing_on && o.valid)
      timing_->pressure_onset(o.since_command_s, o.frac_early, o.frac_late);
    if (comp.switch_sections) sections_cmd_ = sections_wanted_;
  }
  const bool resting = law_may_run && !comp.active && clamp_rest(sp, p_set, p_filt);
  control::PressureController& law = laws_.active();
  control::ControlOutput out{};
  control::ActuatorDemand demand{};
  const bool control_now = law_may_run && !comp.active && !resting;
  if (control_now) {
    if (!was_controlling_) law.reset(actuator_->applied());  // bumpless (re)start
    // The sections commanded this cycle set the nozzle count the section-aware map uses.
    out = law.step({dt_s_, p_set, p_filt, p_raw_, actuator_->applied(),
                    open_nozzles(sections_cmd_, cfg_.nozzles_per_section)});
    trace_gains(out.diag);
    demand.mode = control::ActuatorMode::Control;
    demand.u = out.u;
  } else if (comp.active) {
    demand.mode = control::ActuatorMode::Feedforward;
    demand.position_target = comp.position_target;
  } else if (resting) {
    demand.mode = control::ActuatorMode::Rest;  // under control, at rest: the node stays enabled
  } else if (!law_may_run && d.drive_to_relief) {
    demand.mode = control::ActuatorMode::Relief;
    demand.relief_voltage_v = d.relief_voltage_v;
  }  // else Hold: motor stop, the valve stays where it is
  const control::ActuatorCommand act = actuator_->drive(demand, dt_s_);
  const double volts = act.voltage_v;
  const bool enable = act.enable;
  was_controlling_ = control_now;

  io_.send_valve(volts, enable);
  io_.send_sections(sections_cmd_, now);
  // The sections commanded now against the feedback read this cycle (before the command).
  if (timing_on) timing_->command(static_cast<double>(now) * 1e-9, sections_cmd_, sections_fb);
  can::RigStatus rs{};
  rs.set_point_bar = p_set;
  rs.measured_bar = p_filt;
  rs.target_rate_lpha = op_.manual ? 0.0 : op_.target_rate_lpha;
  rs.controller_state = static_cast<uint8_t>(d.state);
  rs.fault_bits = static_cast<uint16_t>(d.active_faults & 0xFFFFu);  // FaultBits: 16 bits
  io_.send_status(rs, now);

  // 5. Record.
  last_.t_ns = now;
  last_.p_raw_bar = p_raw_;
  last_.p_filt_bar = p_filt;
  last_.p_set_bar = p_set;
  last_.speed_mps = speed_mps_;
  last_.speed_for_setpoint_mps = v_est;
  last_.speed_fusion = fusion_.state();
  last_.applied_rate_lpha = sections_cmd_ != 0u ? applied_rate : 0.0;
  last_.valve_cmd_v = volts;
  last_.valve_enabled = enable;
  last_.controlling = control_now;
  last_.compensating = comp.active;
  last_.clamp_resting = resting;
  last_.sections_cmd_mask = sections_cmd_;
  last_.setpoint_status = sp.status;
  last_.diag = out.diag;
  last_.valve_response = valve;

  const std::size_t n_events = supervisor_.drain_events(events_);
  for (std::size_t i = 0; i < n_events; ++i) ch_.events.try_enqueue(events_[i]);

  if (now >= next_telemetry_ns_) {
    // On the period grid, so the decimated rate is exact.
    next_telemetry_ns_ = next_telemetry_ns_ == 0 ? now + telemetry_period_ns_
                                                 : std::max(next_telemetry_ns_ + telemetry_period_ns_, now);
    push_telemetry();
  }
  const bool changed = d.active_faults != last_status_faults_ ||
                       d.state != last_status_state_ || command_changed_ ||
                       sp.status != last_status_setpoint_ || speed_warnings() != last_status_speed_;
  if (now >= next_status_ns_ || changed) publish_status(now);
}

double ControlLoop::half_travel_s(SectionMask from, SectionMask to) const noexcept {
  // The valves' own learnt timing where it is learnt (section_timing_estimator.hpp), else the
  // configured travel (-1 = not told: none assumed).
  if (!timing_) return 0.5 * std::max(0.0, cfg_.compensation.section_switch_s);
  double m = 0.0;
  const SectionMask changed = from ^ to;
  for (int i = 0; i < timing_->sections(); ++i)
    if (((changed >> i) & 1U) != 0U) m = std::max(m, timing_->half_travel_s(i, ((to >> i) & 1U) != 0U));
  return m;
}

bool ControlLoop::direct_switch_safe(SectionMask from, SectionMask to) const noexcept {
  if (!probe_compensator_) return true;
  const control::ValvePositionModel& m = probe_compensator_->model();
  const double p = std::max(last_.p_set_bar, p_raw_);
  const double after = m.pressure_at(m.position_for(p, open_nozzles(from, cfg_.nozzles_per_section)),
                                     open_nozzles(to, cfg_.nozzles_per_section));
  return std::isfinite(after) && after <= probe_compensator_->params().ceiling_bar;
}

double ControlLoop::probe_section_lead_s(SectionMask from, SectionMask to) noexcept {
  // The plan schedule_sections() would make for this change now, on a second compensator with
  // the same arguments (so also while a move is under way, which a probe must not disturb).
  if (!probe_compensator_) return 0.0;
  if (from == 0u || to == 0u || to == from) return 0.0;
  const bool planned = begin_plan(*probe_compensator_, from, to, last_.p_set_bar, last_.t_ns);
  const double lead = planned ? probe_compensator_->plan().lead_s : 0.0;
  probe_compensator_->cancel();
  return lead;
}

void ControlLoop::schedule_sections(SectionMask wanted, bool law_may_run, double p_set,
                                    int64_t now) noexcept {
  // No compensation from or to a closed boom, nor while the law may not run: the supervisor's
  // own reactions (closing everything, unloading the pump) take the sections as they are.
  if (!compensator_ || !law_may_run || wanted == 0u || sections_cmd_ == 0u) {
    if (compensating()) compensator_->cancel();
    sections_cmd_ = sections_wanted_ = wanted;
    return;
  }
  if (wanted == sections_wanted_) {
    direct_sections_ = false;
    return;
  }
  sections_wanted_ = wanted;
  if (direct_sections_) {
    // field job: a timed change with no time left for its own plan switches at once; a move
    // under way for the change before it goes on (the law corrects the rest after it).
    direct_sections_ = false;
    sections_cmd_ = wanted;
    return;
  }
  const bool opening = open_nozzles(wanted, cfg_.nozzles_per_section) >
                       open_nozzles(sections_cmd_, cfg_.nozzles_per_section);
  const bool planned = begin_plan(*compensator_, sections_cmd_, wanted, p_set, now);
  if (!planned) sections_cmd_ = wanted;
  else (opening ? hold_back_open_s_ : hold_back_close_s_) = compensator_->plan().lead_s;
}

bool ControlLoop::begin_plan(control::SectionChangeCompensator& comp, SectionMask from, SectionMask wanted,
                             double p_set, int64_t now) noexcept {
  // A new request, also in the middle of a move: plan from the sections commanded now and the
  // valve's position estimate (a move under way continues from where it got to).
  const int n_from = open_nozzles(from, cfg_.nozzles_per_section);
  const int n_to = open_nozzles(wanted, cfg_.nozzles_per_section);
  double dead_s = -1.0, switch_s = -1.0, minus_s = 0.0, plus_s = 0.0, hold_s = 0.0;
  const bool opening = n_to > n_from;
  if (timing_) {
    // Plan for the safe end of what the valves may do: closing sections as fast as they
    // plausibly close, opening ones as slow as they plausibly open. Then the valves can only
    // leave more nozzles open than planned, which lowers the pressure: never an over-pressure.
    const SectionMask moving = (wanted ^ from) & (opening ? wanted : ~wanted);
    const control::SectionRampBounds b = timing_->bounds(moving, opening);
    dead_s = opening ? b.dead_hi_s : b.dead_lo_s;
    switch_s = std::max(0.0, (opening ? b.total_hi_s : b.total_lo_s) - dead_s);
    hold_s = b.total_hi_s;  // the law resumes once the slowest is there (or its feedback says so)
    // Each changed valve on its own ramp, at its own safe end.
    std::array<control::SectionRamp, control::kMaxSectionRamps> ramps{};
    int n_ramps = 0;
    bool any_ramp = false;
    const SectionMask changed = wanted ^ from;
    for (int i = 0; i < timing_->sections() && n_ramps < control::kMaxSectionRamps; ++i) {
      if (!((changed >> i) & 1u)) continue;
      const bool opens = (wanted >> i) & 1u;
      const control::ValveTiming& v = timing_->timing(i, opens);
      // The dead time's safe end: the latest for opening valves, the earliest for closing ones.
      const double d = opens ? timing_->dead_hi_s(i, true) : timing_->dead_lo_s(i, false);
      double T = std::max(0.0, (opens ? v.hi() : v.lo()) - d);
      if (T < cfg_.section_instant_below_s) T = 0.0;
      else any_ramp = true;
      const double n_i = static_cast<double>(cfg_.nozzles_per_section[static_cast<std::size_t>(i)]);
      ramps[static_cast<std::size_t>(n_ramps++)] = {opens ? n_i : -n_i, d, T};
    }
    comp.set_section_ramps(ramps.data(), any_ramp ? n_ramps : 0);
    if (any_ramp) switch_s = std::max(switch_s, cfg_.section_instant_below_s);  // not the instant path
    if (!any_ramp) {
      // Instant valves: the switch comes somewhere in the plausible range of the total.
      switch_s = 0.0;
      dead_s = b.total_s;
      minus_s = b.total_s - b.total_lo_s;
      plus_s = b.total_hi_s - b.total_s;
    }
  }
  return comp.begin(static_cast<double>(now) * 1e-9, n_from, n_to, p_set, actuator_->position_estimate(),
                    actuator_->feedforward_rate(), actuator_->pressure_sign_of_positive_voltage(), dead_s,
                    switch_s, minus_s, plus_s, hold_s);
}

bool ControlLoop::clamp_rest(const control::SetpointResult& sp, double p_set,
                             double p_filt) noexcept {
  const bool clamped = !op_.manual && (sp.status == control::SetpointStatus::BelowWindow ||
                                       sp.status == control::SetpointStatus::AboveWindow);
  if (!clamped || cfg_.clamp_rest_band_pct <= 0.0 || !(p_set > 0.0)) {
    clamp_resting_ = false;
    return false;
  }
  const double err_pct = std::fabs(p_filt - p_set) / p_set * 100.0;
  clamp_resting_ = clamp_resting_ ? err_pct <= 2.0 * cfg_.clamp_rest_band_pct
                                  : err_pct <= cfg_.clamp_rest_band_pct;
  return clamp_resting_;
}

void ControlLoop::trace_gains(const control::ControlDiagnostics& d) noexcept {
  if (!std::isfinite(d.kp) || !std::isfinite(d.ti_s) || !std::isfinite(d.td_s)) return;
  GainTrace& g = gains_;
  if (g.samples == 0) {
    g.kp_min = g.kp_max = d.kp;
    g.ti_min_s = g.ti_max_s = d.ti_s;
    g.td_min_s = g.td_max_s = d.td_s;
  } else if (d.kp != gains_prev_.kp || d.ti_s != gains_prev_.ti_s || d.td_s != gains_prev_.td_s) {
    ++g.changes;
  }
  ++g.samples;
  g.kp_min = std::min(g.kp_min, d.kp);
  g.kp_max = std::max(g.kp_max, d.kp);
  g.ti_min_s = std::min(g.ti_min_s, d.ti_s);
  g.ti_max_s = std::max(g.ti_max_s, d.ti_s);
  g.td_min_s = std::min(g.td_min_s, d.td_s);
  g.td_max_s = std::max(g.td_max_s, d.td_s);
  gains_prev_ = d;
}

void ControlLoop::push_telemetry() noexcept {
  const SupervisorDecision& d = supervisor_.decision();
  TelemetrySample s{};
  s.t_ns = last_.t_ns;
  s.p_raw_bar = last_.p_raw_bar;
  s.p_filt_bar = last_.p_filt_bar;
  s.p_set_bar = last_.p_set_bar;
  s.p_true_bar = p_true_bar_;
  s.speed_mps = last_.speed_mps;
  s.speed_filt_mps = last_.speed_for_setpoint_mps;
  s.target_rate_lpha = op_.manual ? 0.0 : op_.target_rate_lpha;
  s.applied_rate_lpha = last_.applied_rate_lpha;
  s.valve_cmd_v = last_.valve_cmd_v;
  s.observer_x_deg = std::isfinite(last_.diag.observer_x_deg) ? last_.diag.observer_x_deg : 0.0;
  s.observer_xd_deg = std::isfinite(last_.diag.observer_xd_deg) ? last_.diag.observer_xd_deg : 0.0;
  s.measured_x_deg = std::isfinite(last_.diag.measured_x_deg) ? last_.diag.measured_x_deg : 0.0;
  s.sections_cmd_mask = last_.sections_cmd_mask;
  s.sections_fb_mask = io_.inputs().sections_fb_mask;
  s.active_faults = d.active_faults;
  s.state = static_cast<uint8_t>(d.state);
  s.setpoint_status = static_cast<uint8_t>(last_.setpoint_status);
  copy_name(s.controller, laws_.active().name());
  if (ch_.telemetry.try_enqueue(s)) return;
  if (backpressure_) {
    // Simulated time: the consumer decides the pace; nothing real is waiting on this loop.
    while (!ch_.telemetry.try_enqueue(s) && !ch_.stop.load(std::memory_order_relaxed))
      std::this_thread::yield();
    return;
  }
  ++telemetry_dropped_;
  ch_.telemetry_dropped.fetch_add(1, std::memory_order_relaxed);
}

void ControlLoop::fill_status(StatusSnapshot& s, int64_t now_ns) const noexcept {
  const SupervisorDecision& d = supervisor_.decision();
  s.t_ns = now_ns;
  s.state = static_cast<uint8_t>(d.state);
  s.active_faults = d.active_faults;
  const auto& counts = supervisor_.fault_counts();
  for (std::size_t i = 0; i < counts.size() && i < s.fault_counts.size(); ++i)
    s.fault_counts[i] = counts[i];
  s.transitions = supervisor_.transitions();
  s.cycles = cycles_;
  s.overruns = overruns_;
  s.skipped_cycles = skipped_;
  s.latency_p50_us = lat_p50_us_;
  s.latency_p99_us = lat_p99_us_;
  s.latency_max_us = lat_max_us_;
  s.loop_heap_allocations = heap_allocations_;
  const can::CanBusStats& bs = io_.bus().stats();
  s.can_rx = bs.rx_frames;
  s.can_tx = bs.tx_frames;
  s.can_tx_dropped = bs.tx_dropped;
  s.can_error_frames = bs.error_frames;
  s.can_bus_off = bs.bus_off;
  s.can_reopens = bs.reopens;
  s.decode_rejects = io_.decode_rejects();
  s.can_state = static_cast<uint8_t>(io_.bus().state());
  s.target_rate_lpha = op_.target_rate_lpha;
  s.p_set_bar = last_.p_set_bar;
  s.spray_on = op_.spray_on;
  s.manual_pressure = op_.manual;
  copy_name(s.controller, laws_.active().name());
  s.last_command = last_command_;
  // field job: the lead a task controller must send ahead by (+ a DDS latency budget).
  s.timed_section_lead_s = lead_provider_->section_lead_s(op_.sections_mask, op_.sections_mask) +
                           config_leads_->params().dds_latency_s;
  // The rate's: a 25 % step either way (a lowering waits on the longer dead time).
  {
    const double n = open_nozzles(sections_cmd_, cfg_.nozzles_per_section), r = op_.target_rate_lpha;
    s.timed_rate_lead_s = std::max(lead_provider_->rate_lead_s(r, r * 1.25, last_.speed_for_setpoint_mps, n),
                                   lead_provider_->rate_lead_s(r, r / 1.25, last_.speed_for_setpoint_mps, n)) +
                          config_leads_->params().dds_latency_s;
  }
  s.timed_pending = static_cast<uint32_t>(timed_.size());
  s.timed_late = timed_late_;
  s.setpoint_status = static_cast<uint8_t>(last_.setpoint_status);
  const auto window = setpoint_.speed_window_mps(op_.target_rate_lpha);
  s.hold_speed_min_mps = window.min_mps;
  s.hold_speed_max_mps = window.max_mps;
  // Job totals
  const control::JobTotals& jt = job_totals_.totals();
  s.job_area_ha = jt.area_ha;
  s.job_volume_l = jt.volume_l;
  s.job_spraying_s = jt.spraying_s;
  s.rate_min_speed_mps =
      std::max(cfg_.setpoint.min_speed_mps, supervisor_.config().speed_resume_mps);
  // Section valves' learnt timing
  if (timing_) {
    s.section_count = static_cast<uint8_t>(timing_->sections());
    for (int i = 0; i < timing_->sections(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      s.section_open_s[k] = timing_->timing(i, true).total_s;
      s.section_close_s[k] = timing_->timing(i, false).total_s;
      s.section_open_unc_s[k] = timing_->timing(i, true).uncertainty_s;
      s.section_close_unc_s[k] = timing_->timing(i, false).uncertainty_s;
      s.section_open_first_s[k] = timing_->timing(i, true).first_total_s;
      s.section_close_first_s[k] = timing_->timing(i, false).first_total_s;
    }
    s.section_slowed_mask = timing_->slowed();
    s.section_deadline_short_mask = timing_->deadline_short();
    s.section_lead_open_s = section_lead_max_s(true);
    s.section_lead_close_s = section_lead_max_s(false);
  }
  // speed fusion
  const control::SpeedFusionState& f = fusion_.state();
  s.speed_fusion_active = cfg_.speed_fusion_enabled && f.ground_seen;
  s.speed_slip = s.speed_fusion_active ? f.slip : control::kNaN;
  s.speed_slip_sigma =
      s.speed_fusion_active ? f.wheel_factor_sigma / cfg_.speed_fusion.wheel_calibration : control::kNaN;
  s.speed_fused_mps = s.speed_fusion_active ? f.speed_mps : control::kNaN;
  s.speed_fused_sigma_mps = s.speed_fusion_active ? f.speed_sigma_mps : control::kNaN;
  s.speed_ground_source = static_cast<uint8_t>(f.ground_source);
  s.speed_ground_age_s = f.ground_seen ? f.ground_age_s : control::kNaN;
  s.speed_ground_dropout = s.speed_fusion_active && f.dropout_warning;
  s.speed_sources_disagree = s.speed_fusion_active && f.disagreement;
  // Section valves' learnt dead time and the return valve's learnt delay
  if (timing_) {
    s.section_dead_told = true;  // every valve's, each way (dead_time_s or the per-valve arrays)
    for (int i = 0; i < timing_->sections(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      s.section_dead_told = s.section_dead_told && timing_->told_dead_s(i, true) >= 0.0 && timing_->told_dead_s(i, false) >= 0.0;
      const control::ValveTiming &vo = timing_->timing(i, true), &vc = timing_->timing(i, false);
      s.section_open_dead_s[k] = vo.dead_s;
      s.section_close_dead_s[k] = vc.dead_s;
      s.section_open_dead_lo_s[k] = timing_->dead_lo_s(i, true);
      s.section_open_dead_hi_s[k] = timing_->dead_hi_s(i, true);
      s.section_close_dead_lo_s[k] = timing_->dead_lo_s(i, false);
      s.section_close_dead_hi_s[k] = timing_->dead_hi_s(i, false);
      s.section_open_dead_onsets[k] = static_cast<uint16_t>(std::min(vo.dead_switches, 65535));
      s.section_close_dead_onsets[k] = static_cast<uint16_t>(std::min(vc.dead_switches, 65535));
    }
  }
  if (compensator_) {
    s.return_delay_lower_s = compensator_->learnt_delay_s(false);
    s.return_delay_raise_s = compensator_->learnt_delay_s(true);
    s.return_delay_lower_samples = static_cast<uint32_t>(compensator_->learnt_delay_samples(false));
    s.return_delay_raise_samples = static_cast<uint32_t>(compensator_->learnt_delay_samples(true));
    s.return_delay_lower_identified_s = compensator_->params().delay_lower_s;
    s.return_delay_raise_identified_s = compensator_->params().delay_raise_s;
  }
}

void ControlLoop::publish_status(int64_t now_ns) noexcept {
  StatusSnapshot s{};
  fill_status(s, now_ns);
  ch_.status.try_enqueue(s);  // full: the io thread is behind; the next one carries the news
  next_status_ns_ = now_ns + status_period_ns_;
  last_status_faults_ = s.active_faults;
  last_status_state_ = static_cast<SupervisorState>(s.state);
  last_status_setpoint_ = last_.setpoint_status;
  command_changed_ = false;
  // speed fusion: its warnings go out at once, and are counted for the report
  last_status_speed_ = speed_warnings();
  if (s.speed_ground_dropout) ++speed_status_.dropout;
  if (s.speed_sources_disagree) ++speed_status_.disagreement;
  ++speed_status_.published;
}

void ControlLoop::command_safe_stop(int64_t now_ns) noexcept {
  if (compensating()) compensator_->cancel();
  sections_cmd_ = sections_wanted_ = 0u;
  io_.send_valve(0.0, false);
  io_.send_sections(0u, now_ns);
  last_.valve_cmd_v = 0.0;
  last_.valve_enabled = false;
  last_.sections_cmd_mask = 0;
}

}  // namespace spray::daemon
