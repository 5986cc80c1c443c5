#include "spray/dds/sample_conversion.hpp"

#include <algorithm>
#include <cstring>

#include "spray/daemon/fault_ids.hpp"

namespace spray::daemon {

std::string_view bounded_view(const char* s, std::size_t capacity) noexcept {
  std::size_t n = 0;
  while (n < capacity && s[n] != '\0') ++n;
  return {s, n};
}

void to_dds(const TelemetrySample& in, std::string_view rig_id, spray_rig_Telemetry& out) noexcept {
  copy_bounded(out.rig_id, rig_id);
  out.t_ns = in.t_ns;
  out.p_raw_bar = in.p_raw_bar;
  out.p_filt_bar = in.p_filt_bar;
  out.p_set_bar = in.p_set_bar;
  out.p_true_bar = in.p_true_bar;
  out.speed_mps = in.speed_mps;
  out.speed_filt_mps = in.speed_filt_mps;
  out.target_rate_lpha = in.target_rate_lpha;
  out.applied_rate_lpha = in.applied_rate_lpha;
  out.valve_cmd_v = in.valve_cmd_v;
  out.observer_x_deg = in.observer_x_deg;
  out.observer_xd_deg = in.observer_xd_deg;
  out.measured_x_deg = in.measured_x_deg;
  out.sections_cmd_mask = in.sections_cmd_mask;
  out.sections_fb_mask = in.sections_fb_mask;
  out.active_faults = in.active_faults;
  out.state = in.state;
  out.setpoint_status = in.setpoint_status;
  copy_bounded(out.controller, view(in.controller));
}

void from_dds(const spray_rig_Telemetry& in, TelemetrySample& out) noexcept {
  out.t_ns = in.t_ns;
  out.p_raw_bar = in.p_raw_bar;
  out.p_filt_bar = in.p_filt_bar;
  out.p_set_bar = in.p_set_bar;
  out.p_true_bar = in.p_true_bar;
  out.speed_mps = in.speed_mps;
  out.speed_filt_mps = in.speed_filt_mps;
  out.target_rate_lpha = in.target_rate_lpha;
  out.applied_rate_lpha = in.applied_rate_lpha;
  out.valve_cmd_v = in.valve_cmd_v;
  out.observer_x_deg = in.observer_x_deg;
  out.observer_xd_deg = in.observer_xd_deg;
  out.measured_x_deg = in.measured_x_deg;
  out.sections_cmd_mask = in.sections_cmd_mask;
  out.sections_fb_mask = in.sections_fb_mask;
  out.active_faults = in.active_faults;
  out.state = in.state;
  out.setpoint_status = in.setpoint_status;
  const std::string_view c = bounded_view(in.controller, sizeof in.controller);
  out.controller = {};
  std::copy_n(c.data(), std::min(c.size(), out.controller.size() - 1), out.controller.data());
}

void to_dds(const StatusSnapshot& in, const StatusIdentity& id, spray_rig_Status& out) noexcept {
  copy_bounded(out.rig_id, id.rig_id);
  out.t_ns = in.t_ns;
  out.state = in.state;
  copy_bounded(out.state_name, to_string(static_cast<SupervisorState>(in.state)));
  out.active_faults = in.active_faults;
  // One entry per known fault, so a reader sees counts of inactive faults too.
  static_assert(kFaultCount <= spray_rig_MAX_FAULTS, "IDL fault array too small");
  out.fault_count = static_cast<uint8_t>(kFaultCount);
  for (std::size_t i = 0; i < spray_rig_MAX_FAULTS; ++i) {
    auto& e = out.faults[i];
    if (i < kFaultCount) {
      copy_bounded(e.name, to_string(static_cast<FaultId>(i)));
      e.active = (in.active_faults & (1u << i)) != 0;
      e.count = in.fault_counts[i];
    } else {
      e = spray_rig_FaultEntry{};
    }
  }
  out.transitions = in.transitions;
  out.cycles = in.cycles;
  out.overruns = in.overruns;
  out.skipped_cycles = in.skipped_cycles;
  out.latency_p50_us = in.latency_p50_us;
  out.latency_p99_us = in.latency_p99_us;
  out.latency_max_us = in.latency_max_us;
  out.loop_heap_allocations = in.loop_heap_allocations;
  out.can_rx = in.can_rx;
  out.can_tx = in.can_tx;
  out.can_tx_dropped = in.can_tx_dropped;
  out.can_error_frames = in.can_error_frames;
  out.can_bus_off = in.can_bus_off;
  out.can_reopens = in.can_reopens;
  out.decode_rejects = in.decode_rejects;
  out.can_state = in.can_state;
  copy_bounded(out.config_identity, id.config_identity);
  copy_bounded(out.version, id.version);
  out.target_rate_lpha = in.target_rate_lpha;
  out.p_set_bar = in.p_set_bar;
  out.spray_on = in.spray_on;
  out.manual_pressure = in.manual_pressure;
  copy_bounded(out.controller, view(in.controller));
  out.last_command.sequence_no = in.last_command.sequence;
  out.last_command.accepted = in.last_command.accepted;
  copy_bounded(out.last_command.reason,
               bounded_view(in.last_command.reason.data(), in.last_command.reason.size()));
  out.setpoint_status = in.setpoint_status;
  out.hold_speed_min_mps = in.hold_speed_min_mps;
  out.hold_speed_max_mps = in.hold_speed_max_mps;
  // Job totals
  out.job_area_ha = in.job_area_ha;
  out.job_volume_l = in.job_volume_l;
  out.job_spraying_s = in.job_spraying_s;
  out.rate_min_speed_mps = in.rate_min_speed_mps;
  // section valves' learnt timing
  out.section_count = in.section_count;
  for (std::size_t i = 0; i < in.section_open_s.size(); ++i) {
    out.section_open_s[i] = in.section_open_s[i];
    out.section_close_s[i] = in.section_close_s[i];
    out.section_open_unc_s[i] = in.section_open_unc_s[i];
    out.section_close_unc_s[i] = in.section_close_unc_s[i];
    out.section_open_first_s[i] = in.section_open_first_s[i];
    out.section_close_first_s[i] = in.section_close_first_s[i];
  }
  out.section_slowed_mask = in.section_slowed_mask;
  out.section_deadline_short_mask = in.section_deadline_short_mask;
  out.section_lead_open_s = in.section_lead_open_s;
  out.section_lead_close_s = in.section_lead_close_s;
  // speed fusion
  out.speed_fusion_active = in.speed_fusion_active;
  out.speed_slip = in.speed_slip;
  out.speed_slip_sigma = in.speed_slip_sigma;
  out.speed_fused_mps = in.speed_fused_mps;
  out.speed_fused_sigma_mps = in.speed_fused_sigma_mps;
  out.speed_ground_source = in.speed_ground_source;
  out.speed_ground_age_s = in.speed_ground_age_s;
  out.speed_ground_dropout = in.speed_ground_dropout;
  out.speed_sources_disagree = in.speed_sources_disagree;
  out.timed_section_lead_s = in.timed_section_lead_s;  // field job
  out.timed_rate_lead_s = in.timed_rate_lead_s;
  out.timed_pending = in.timed_pending;
  out.timed_late = in.timed_late;
  // section valves' learnt dead time, the return valve's learnt delay
  for (std::size_t i = 0; i < in.section_open_dead_s.size(); ++i) {
    out.section_open_dead_s[i] = in.section_open_dead_s[i];
    out.section_close_dead_s[i] = in.section_close_dead_s[i];
    out.section_open_dead_lo_s[i] = in.section_open_dead_lo_s[i];
    out.section_open_dead_hi_s[i] = in.section_open_dead_hi_s[i];
    out.section_close_dead_lo_s[i] = in.section_close_dead_lo_s[i];
    out.section_close_dead_hi_s[i] = in.section_close_dead_hi_s[i];
    out.section_open_dead_onsets[i] = in.section_open_dead_onsets[i];
    out.section_close_dead_onsets[i] = in.section_close_dead_onsets[i];
  }
  out.section_dead_told = in.section_dead_told;
  out.return_delay_lower_s = in.return_delay_lower_s;
  out.return_delay_raise_s = in.return_delay_raise_s;
  out.return_delay_lower_samples = in.return_delay_lower_samples;
  out.return_delay_raise_samples = in.return_delay_raise_samples;
  out.return_delay_lower_identified_s = in.return_delay_lower_identified_s;
  out.return_delay_raise_identified_s = in.return_delay_raise_identified_s;
}

void to_dds(const OperatorCommand& in, std::string_view rig_id, spray_rig_Command& out) noexcept {
  copy_bounded(out.rig_id, rig_id);
  out.sequence_no = in.sequence;
  out.kind = static_cast<spray_rig_CommandKind>(in.kind);
  out.value = in.value;
  out.sections_mask = in.sections_mask;
  copy_bounded(out.controller, view(in.controller));
  out.at_ns = in.at_ns;  // field job
}

void from_dds(const spray_rig_Command& in, OperatorCommand& out) noexcept {
  // A peer with a newer IDL may send a kind this enum does not list: loading it as the C enum
  // would be undefined behaviour in C++ (its range is 0..7), so read the wire's int32 as such.
  int32_t kind = 0;
  static_assert(sizeof kind == sizeof in.kind);
  std::memcpy(&kind, &in.kind, sizeof kind);
  out.kind = static_cast<OperatorCommand::Kind>(kind >= 0 && kind <= 255 ? kind : 255);
  out.sequence = in.sequence_no;
  out.value = in.value;
  out.sections_mask = in.sections_mask;
  out.at_ns = in.at_ns;  // field job: CLOCK_REALTIME here; the io thread converts it
  const std::string_view c = bounded_view(in.controller, sizeof in.controller);
  out.controller = {};
  std::copy_n(c.data(), std::min(c.size(), out.controller.size() - 1), out.controller.data());
}

}  // namespace spray::daemon
