#include "spray/daemon/rig_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "spray/control/nozzle_flow.hpp"
#include "spray/control/stability.hpp"
#include "spray/daemon/section_mask.hpp"
#include "spray/daemon/supervisor_config.hpp"

namespace spray::daemon {
namespace {

using control::AntiWindup;
using control::OutputKind;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Re-throws a library's std::invalid_argument at the position of the table it came from.
template <class F>
auto checked(const ConfigView& v, std::string_view key, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    v.fail(key, e.what());
  }
}

AntiWindup anti_windup(const ConfigView& v, AntiWindup fallback) {
  const char* def = fallback == AntiWindup::None                     ? "none"
                    : fallback == AntiWindup::ConditionalIntegration ? "conditional_integration"
                                                                     : "back_calculation";
  const std::string s =
      v.get_enum("anti_windup", {"none", "conditional_integration", "back_calculation"}, def);
  if (s == "none") return AntiWindup::None;
  if (s == "conditional_integration") return AntiWindup::ConditionalIntegration;
  return AntiWindup::BackCalculation;
}

OutputKind output_kind(const ConfigView& v, OutputKind fallback) {
  const std::string s = v.get_enum("output", {"voltage", "aperture"},
                                   fallback == OutputKind::MotorVoltage ? "voltage" : "aperture");
  return s == "voltage" ? OutputKind::MotorVoltage : OutputKind::AperturePercent;
}

double get_ti(const ConfigView& v, std::string_view key, double fallback) {
  // 0 in the file means "no integral action" (TOML has inf, but 0 is what people write).
  const double ti = v.get_or<double>(key, std::isinf(fallback) ? 0.0 : fallback,
                                     Range::non_negative());
  return ti == 0.0 ? kInf : ti;
}

void read_pid(const ConfigView& v, control::PidParams& p) {
  p.kp = v.get_or<double>("kp", p.kp, {-1e4, 1e4});
  p.ti_s = get_ti(v, "ti_s", p.ti_s);
  p.td_s = v.get_or<double>("td_s", p.td_s, Range::closed(0, 100));
  p.derivative_filter_n = v.get_or<double>("derivative_filter_n", p.derivative_filter_n, {1, 1000});
  p.setpoint_weight = v.get_or<double>("setpoint_weight", p.setpoint_weight, {0, 1});
  p.u_min = v.get_or<double>("u_min", p.u_min, {-1e3, 1e3});
  p.u_max = v.get_or<double>("u_max", p.u_max, {-1e3, 1e3});
  p.anti_windup = anti_windup(v, p.anti_windup);
  p.tracking_time_s = v.get_or<double>("tracking_time_s", p.tracking_time_s, {0, 100});
  if (p.u_max <= p.u_min) v.fail("u_max", "must be above u_min");
}

void read_smc(const ConfigView& v, control::SlidingModeParams& p, double loop_dt_s,
              double k_n_lpm_per_sqrtpa) {
  auto& o = p.observer;
  o.dt_s = loop_dt_s;
  o.k_m_deg_per_vs = v.get_or<double>("k_m_deg_per_vs", o.k_m_deg_per_vs, Range::positive());
  o.c0_v = v.get_or<double>("c0_v", o.c0_v, Range::non_negative());
  o.c1_v = v.get_or<double>("c1_v", o.c1_v, Range::non_negative());
  o.e_per_s = v.get_or<double>("E", o.e_per_s, Range::closed(0, 1000));
  o.h_hat_s = v.get_or<double>("h_hat_s", o.h_hat_s, Range::closed(0, 2));
  o.follow_direction = v.get_or<bool>("h_hat_follows_direction", o.follow_direction);
  o.h_hat_open_s = v.get_or<double>("h_hat_up_s", o.h_hat_open_s, Range::closed(0, 2));
  o.h_hat_close_s = v.get_or<double>("h_hat_down_s", o.h_hat_close_s, Range::closed(0, 2));
  o.h_max_s = v.get_or<double>("h_max_s", o.h_max_s, {0, 2, true, false});
  o.delay_uncertainty_frac =
      v.get_or<double>("delay_uncertainty_frac", o.delay_uncertainty_frac, {0, 1, false, true});
  o.ripple_margin_deg = v.get_or<double>("ripple_margin_deg", o.ripple_margin_deg, Range::closed(0, 10));
  p.a_per_s = v.get_or<double>("a_per_s", p.a_per_s, Range::non_negative());
  p.u_d_v = v.get_or<double>("u_d_v", p.u_d_v, Range::non_negative());
  p.u_max_v = v.get_or<double>("u_max_v", p.u_max_v, Range::positive());
  p.boundary_layer_deg =
      v.get_or<double>("boundary_layer_deg", p.boundary_layer_deg, Range::non_negative());
  p.correction_lowpass_hz =
      v.get_or<double>("correction_lowpass_hz", p.correction_lowpass_hz, Range::closed(0, 500));
  p.setpoint_rate_lowpass_hz =
      v.get_or<double>("setpoint_rate_lowpass_hz", p.setpoint_rate_lowpass_hz, Range::closed(0, 500));
  p.rest_min_rate_deg_s = v.get_or<double>("rest_min_rate_deg_s", p.rest_min_rate_deg_s, Range::closed(0, 100));
  p.zero_inside_dead_zone = v.get_or<bool>("zero_inside_dead_zone", p.zero_inside_dead_zone);
  p.ramp_dead_zone_feedforward =
      v.get_or<bool>("ramp_dead_zone_feedforward", p.ramp_dead_zone_feedforward);
  p.ramp_boundary_layer_deg =
      v.get_or<double>("ramp_boundary_layer_deg", p.ramp_boundary_layer_deg, Range::closed(0, 10));
  p.rest_enter_pct = v.get_or<double>("rest_enter_pct", p.rest_enter_pct, {0, 50, false, true});
  p.rest_release_pct = v.get_or<double>("rest_release_pct", p.rest_release_pct, {0, 50, false, true});
  p.rest_release_min_bar =
      v.get_or<double>("rest_release_min_bar", p.rest_release_min_bar, Range::closed(0, 5));
  if (p.rest_release_pct < p.rest_enter_pct) v.fail("rest_release_pct", "must be >= rest_enter_pct");
  p.dead_zone_compensation = v.get_or<bool>("dead_zone_compensation", p.dead_zone_compensation);
  p.observer_uses_raw_pressure =
      v.get_or<bool>("observer_uses_raw_pressure", p.observer_uses_raw_pressure);
  auto& g = p.gain;
  g.enabled = v.get_or<bool>("gain_adaptation", g.enabled);
  g.caution_frac = v.get_or<double>("gain_caution_frac", g.caution_frac, {0, 1, false, true});
  g.limit_frac = v.get_or<double>("gain_limit_frac", g.limit_frac, {0, 1, false, true});
  g.min_travel_deg = v.get_or<double>("gain_min_travel_deg", g.min_travel_deg, {0, 90, true, false});
  g.settle_s = v.get_or<double>("gain_settle_s", g.settle_s, {0, 10, true, false});
  g.blend = v.get_or<double>("gain_blend", g.blend, {0, 1, true, false});
  p.map.alpha_sqrtpa_per_deg = v.get_or<double>("map_alpha", p.map.alpha_sqrtpa_per_deg);
  p.map.beta_sqrtpa = v.get_or<double>("map_beta", p.map.beta_sqrtpa);
  p.map.gamma_deg = v.get_or<double>("map_gamma", p.map.gamma_deg);
  // Section-aware map (rigs.md balance); K_n comes from the [nozzles] size.
  p.sections.pump_flow_lpm = v.get_or<double>("pump_flow_lpm", p.sections.pump_flow_lpm, {0, 1e4});
  p.sections.nominal_nozzles = static_cast<int>(
      v.get_or<int64_t>("nominal_nozzles", p.sections.nominal_nozzles, {1, 100000}));
  p.sections.k_n_lpm_per_sqrtpa = k_n_lpm_per_sqrtpa;
  if (o.c0_v > o.c1_v) v.fail("c0_v", "the dead zone needs c0 <= c1 (002 eq. 2)");
  const double h_used = std::max({o.h_hat_s, o.follow_direction ? o.h_hat_open_s : 0.0,
                                  o.follow_direction ? o.h_hat_close_s : 0.0});
  if (h_used > o.h_max_s) v.fail("h_max_s", "must cover every delay estimate h_hat");
  // Construct once here so the law's own checks report at this table.
  checked(v, "", [&] { control::SlidingModeLaw2 probe(p); return 0; });
}

void read_sources(const ConfigView& v, can::GroundSpeedConfig& g) {
  const auto names = v.get_array_or<std::string>("sources", {"wheel", "ground", "machine"});
  std::vector<can::SpeedSourceConfig> out;
  const int sa = static_cast<int>(v.get_or<int64_t>("source_address", -1, {-1, 253}));
  for (std::size_t i = 0; i < names.size(); ++i) {
    can::SpeedSource kind{};
    const std::string key = "sources[" + std::to_string(i) + "]";
    if (names[i] == "wheel") kind = can::SpeedSource::WheelBased;
    else if (names[i] == "ground") kind = can::SpeedSource::GroundBased;
    else if (names[i] == "machine") kind = can::SpeedSource::MachineSelected;
    else v.fail(key, "must be one of wheel, ground, machine, got '" + names[i] + "'");
    bool found = false;
    for (const auto& s : g.sources)
      if (s.source == kind) {
        out.push_back(s);
        found = true;
      }
    if (!found) v.fail(key, "no default message for this source");
    out.back().source_address = sa;
  }
  if (out.empty()) v.fail("sources", "needs at least one speed source");
  g.sources = out;
  g.stale_after_ms = static_cast<int>(v.get_or<int64_t>("stale_after_ms", g.stale_after_ms, {1, 10000}));
  g.require_direction = v.get_or<bool>("require_direction", g.require_direction);
}

void read_heartbeat(const ConfigView& v, can::HeartbeatConfig& h) {
  h.message = v.get_or<std::string>("heartbeat_message", h.message);
  h.timeout_ms = static_cast<int>(v.get_or<int64_t>("heartbeat_timeout_ms", h.timeout_ms, {1, 60000}));
}

void read_can(const ConfigView& root, RigConfig& c, const std::string& config_dir) {
  const ConfigView v = root.table("can");
  c.can_interface = v.get_or<std::string>("interface", "can0");
  const std::string dbc = v.require<std::string>("dbc");
  c.dbc_path = std::filesystem::path(dbc).is_absolute()
                   ? dbc
                   : (std::filesystem::path(config_dir) / dbc).lexically_normal().string();
  if (!std::filesystem::exists(c.dbc_path)) v.fail("dbc", "file not found: " + c.dbc_path);
  c.can_receive_buffer_kib =
      static_cast<int>(v.get_or<int64_t>("receive_buffer_kib", c.can_receive_buffer_kib, {64, 65536}));

  auto& p = c.io.pressure;
  const ConfigView pv = v.table("pressure");
  p.pdo_message = pv.get_or<std::string>("message", p.pdo_message);
  p.pressure_signal = pv.get_or<std::string>("signal", p.pressure_signal);
  p.node_id = static_cast<int>(pv.get_or<int64_t>("node_id", p.node_id, {-1, 127}));
  const std::string unit = pv.get_enum("unit", {"dbc", "bar", "mbar", "kPa", "MPa", "Pa", "psi"}, "dbc");
  p.unit = unit == "dbc" ? can::PressureUnit::FromDbc : can::parse_pressure_unit(unit);
  p.min_valid_bar = pv.get_or<double>("min_valid_bar", p.min_valid_bar, {-10, 1000});
  p.max_valid_bar = pv.get_or<double>("max_valid_bar", p.max_valid_bar, {-10, 1000});
  if (p.max_valid_bar <= p.min_valid_bar) pv.fail("max_valid_bar", "must be above min_valid_bar");
  p.error_raw_values = pv.get_array_or<int64_t>("error_raw_values", p.error_raw_values);
  p.stale_after_ms = static_cast<int>(pv.get_or<int64_t>("stale_after_ms", p.stale_after_ms, {1, 10000}));
  read_heartbeat(pv, p.heartbeat);

  read_sources(v.table("speed"), c.io.speed);

  auto& val = c.io.valve;
  const ConfigView vv = v.table("valve");
  val.node_id = static_cast<int>(vv.get_or<int64_t>("node_id", val.node_id, {-1, 127}));
  val.command_message = vv.get_or<std::string>("command_message", val.command_message);
  val.command_signal = vv.get_or<std::string>("command_signal", val.command_signal);
  val.status_message = vv.get_or<std::string>("status_message", val.status_message);
  val.command_timeout_ms =
      static_cast<int>(vv.get_or<int64_t>("command_timeout_ms", val.command_timeout_ms, {1, 10000}));
  read_heartbeat(vv, val.heartbeat);

  auto& sec = c.io.sections;
  const ConfigView sv = v.table("sections");
  sec.node_id = static_cast<int>(sv.get_or<int64_t>("node_id", sec.node_id, {-1, 127}));
  sec.command_message = sv.get_or<std::string>("command_message", sec.command_message);
  sec.feedback_message = sv.get_or<std::string>("feedback_message", sec.feedback_message);
  sec.feedback_stale_after_ms = static_cast<int>(
      sv.get_or<int64_t>("feedback_stale_after_ms", sec.feedback_stale_after_ms, {1, 10000}));
  c.io.section_command_period_ms = static_cast<int>(
      sv.get_or<int64_t>("command_period_ms", c.io.section_command_period_ms, {1, 10000}));
  read_heartbeat(sv, sec.heartbeat);

  const ConfigView st = v.table("status");
  c.io.send_status = st.get_or<bool>("enabled", c.io.send_status);
  c.io.status.message = st.get_or<std::string>("message", c.io.status.message);
  c.io.status_period_ms =
      static_cast<int>(st.get_or<int64_t>("period_ms", c.io.status_period_ms, {10, 10000}));
}

void read_loop(const ConfigView& root, RigConfig& c) {
  const ConfigView v = root.table("loop");
  c.loop_rate_hz = v.get_or<double>("rate_hz", 1000.0, Range::closed(10, 10000));
  c.rt.enabled = v.get_or<bool>("realtime", c.rt.enabled);
  c.rt.priority = static_cast<int>(v.get_or<int64_t>("priority", c.rt.priority, {1, 99}));
  c.rt.cpu_affinity = static_cast<int>(v.get_or<int64_t>("cpu", c.rt.cpu_affinity, {-1, 1023}));
  c.rt.lock_memory = v.get_or<bool>("lock_memory", c.rt.lock_memory);
  // Memory (rt_setup.hpp): pre-faulted reserves and every thread's whole (locked) stack.
  c.rt.prefault_stack_bytes = static_cast<std::size_t>(
      v.get_or<int64_t>("prefault_stack_kib", 64, {0, 65536}) * 1024);
  c.rt.prefault_heap_bytes = static_cast<std::size_t>(
      v.get_or<int64_t>("prefault_heap_kib", 1024, {0, 1 << 20}) * 1024);
  c.rt.loop_stack_bytes =
      static_cast<std::size_t>(v.get_or<int64_t>("stack_kib", 256, {64, 65536}) * 1024);
  c.rt.thread_stack_bytes =
      static_cast<std::size_t>(v.get_or<int64_t>("thread_stack_kib", 256, {64, 65536}) * 1024);
  if (c.rt.prefault_stack_bytes + 64 * 1024 > c.rt.loop_stack_bytes)
    v.fail("prefault_stack_kib", "must leave 64 KiB of loop.stack_kib free");
  c.rt.allow_non_rt = v.get_or<bool>("allow_non_rt", c.rt.allow_non_rt);
  // PM QoS (rt_setup.hpp CpuLatencyRequest): -1 = no request.
  c.rt.cpu_dma_latency_us = static_cast<int>(v.get_or<int64_t>(
      "cpu_dma_latency_us", c.rt.cpu_dma_latency_us, {-1, 1000000}));
  c.io_fifo_priority = static_cast<int>(v.get_or<int64_t>("io_priority", c.io_fifo_priority, {0, 98}));
  if (c.io_fifo_priority >= c.rt.priority)
    v.fail("io_priority", "must be below the loop's priority");
  c.overrun.safe_after_streak =
      static_cast<uint32_t>(v.get_or<int64_t>("overrun_safe_streak", 10, {0, 1000000}));
  c.overrun.skip_missed = v.get_or<bool>("skip_missed_cycles", c.overrun.skip_missed);
  c.loop.telemetry_rate_hz = v.get_or<double>("telemetry_rate_hz", 100.0, {0.1, 1000});
  c.loop.status_rate_hz = v.get_or<double>("status_rate_hz", 2.0, {0.1, 100});
  c.loop.rate_hz = c.loop_rate_hz;
  checked(v, "", [&] { validate_rt_settings(c.rt); return 0; });
}

void read_process(const ConfigView& root, RigConfig& c) {
  // nozzles
  const ConfigView nz = root.table("nozzles");
  c.loop.setpoint.nozzle_size = nz.get_or<std::string>("iso_size", "03");
  checked(nz, "iso_size", [&] { return control::make_nozzle_model(c.loop.setpoint.nozzle_size); });
  c.loop.setpoint.spacing_m = nz.get_or<double>("spacing_m", 0.5, {0, 10, true, false});
  const auto per = nz.get_array_or<int64_t>("per_section", {3, 3, 3, 3}, Range::closed(1, 1000));
  if (per.empty() || per.size() > static_cast<std::size_t>(daemon::kMaxSections))
    nz.fail("per_section", "needs 1 to " + std::to_string(daemon::kMaxSections) + " sections");
  c.loop.nozzles_per_section.assign(per.begin(), per.end());
  c.loop.setpoint.p_min_bar = nz.get_or<double>("p_min_bar", 1.0, Range::positive());
  c.loop.setpoint.p_max_bar = nz.get_or<double>("p_max_bar", 6.0, Range::positive());
  if (c.loop.setpoint.p_max_bar <= c.loop.setpoint.p_min_bar)
    nz.fail("p_max_bar", "must be above p_min_bar");

  // set point and speed
  const ConfigView sp = root.table("setpoint");
  c.loop.setpoint.min_speed_mps = sp.get_or<double>("min_speed_mps", 0.1, Range::positive());
  c.loop.clamp_rest_band_pct = sp.get_or<double>("clamp_rest_band_pct", 0.0, Range::closed(0, 50));
  c.loop.speed_filter.time_constant_s = sp.get_or<double>("speed_filter_tau_s", 0.5, {0, 10});
  c.loop.speed_filter.use_reference_in_band = sp.get_or<bool>("use_reference_in_band", false);
  c.loop.speed_filter.reference_band_mps = sp.get_or<double>("reference_band_mps", 0.15, {0, 5});
  c.loop.speed_filter.lead_s = sp.get_or<double>("speed_lead_s", 0.0, {0, 2});
  c.loop.speed_filter.accel_time_constant_s =
      sp.get_or<double>("speed_accel_tau_s", c.loop.speed_filter.accel_time_constant_s, {0, 10});
  auto& sf = c.loop.speed_filter;
  sf.mode = sp.get_enum("speed_filter", {"lowpass", "kalman"}, "lowpass") == "kalman"
                ? control::SpeedFilterMode::Kalman
                : control::SpeedFilterMode::LowPass;
  sf.jerk_psd = sp.get_or<double>("speed_kalman_jerk_psd", sf.jerk_psd, {0, 1e4});
  sf.measurement_noise_mps =
      sp.get_or<double>("speed_kalman_noise_mps", sf.measurement_noise_mps, {0, 10, true, false});
  sf.lead_decel_s = sp.get_or<double>("speed_lead_decel_s", sf.lead_s, {0, 2});
  sf.accel_deadband_mps2 = sp.get_or<double>("speed_accel_deadband_mps2", 0.0, {0, 10});
  sf.steady_q = sp.get_or<double>("speed_steady_q", sf.steady_q, {0, 100});
  sf.cusum_drift_sigma = sp.get_or<double>("speed_ramp_cusum_drift_sigma", sf.cusum_drift_sigma, {0, 10});
  sf.cusum_threshold_sigma =
      sp.get_or<double>("speed_ramp_cusum_threshold_sigma", sf.cusum_threshold_sigma, {0, 100});
  sf.steady_after_s = sp.get_or<double>("speed_steady_after_s", sf.steady_after_s, {0, 10});
  sf.play_mps = sp.get_or<double>("speed_play_mps", 0.0, {0, 1});
  sf.ramp_accel_deadband_mps2 =
      sp.get_or<double>("speed_ramp_accel_deadband_mps2", sf.accel_deadband_mps2, {0, 10});
  sf.output_slew_mps2 = sp.get_or<double>("speed_output_slew_mps2", 0.0, {0, 1000});

  // operator defaults and limits
  const ConfigView op = root.table("operator");
  auto& lim = c.loop.limits;
  lim.min_rate_lpha = op.get_or<double>("min_rate_lpha", lim.min_rate_lpha, Range::positive());
  lim.max_rate_lpha = op.get_or<double>("max_rate_lpha", lim.max_rate_lpha, Range::positive());
  if (lim.max_rate_lpha <= lim.min_rate_lpha) op.fail("max_rate_lpha", "must be above min_rate_lpha");
  c.loop.target_rate_lpha =
      op.get_or<double>("target_rate_lpha", 200.0, Range::closed(lim.min_rate_lpha, lim.max_rate_lpha));
  c.loop.spray_on_at_start = op.get_or<bool>("spray_on_at_start", true);
  lim.min_manual_bar = op.get_or<double>("min_manual_bar", lim.min_manual_bar, Range::positive());
  lim.max_manual_bar = op.get_or<double>("max_manual_bar", lim.max_manual_bar, Range::positive());
  if (lim.max_manual_bar <= lim.min_manual_bar) op.fail("max_manual_bar", "must be above min_manual_bar");

  // pressure filters
  const ConfigView f = root.table("filters");
  auto& fp = c.loop.filters;
  fp.sample_rate_hz = c.loop_rate_hz;
  fp.notch_hz = f.get_or<double>("notch_hz", fp.notch_hz, Range::closed(0, c.loop_rate_hz / 2));
  fp.notch_q = f.get_or<double>("notch_q", fp.notch_q, {0.1, 100});
  fp.notch_harmonics = static_cast<int>(f.get_or<int64_t>("notch_harmonics", fp.notch_harmonics, {1, 4}));
  fp.lowpass_hz = f.get_or<double>("lowpass_hz", fp.lowpass_hz, Range::closed(0, c.loop_rate_hz / 2));
  fp.lowpass_order = f.get_enum("lowpass_order", {"first", "butterworth2"}, "butterworth2") == "first"
                         ? control::LowPassOrder::First
                         : control::LowPassOrder::SecondButterworth;
  checked(f, "", [&] { control::PressureFilterChain probe(fp); return 0; });
  c.loop.filter_warmup_ns = static_cast<int64_t>(
      f.get_or<double>("warmup_ms", 0.0, Range::closed(0, 1000)) * 1e6);

  // actuator
  const ConfigView a = root.table("actuator");
  c.loop.actuator = a.get_enum("kind", {"motor_voltage", "time_proportioning"}, "motor_voltage") ==
                            "motor_voltage"
                        ? ActuatorKind::MotorVoltage
                        : ActuatorKind::TimeProportioning;
  auto& m = c.loop.motor;
  m.u_max_v = a.get_or<double>("u_max_v", m.u_max_v, {0, 48, true, false});
  m.dead_zone_compensation_v =
      a.get_or<double>("dead_zone_compensation_v", m.dead_zone_compensation_v, {0, 48});
  m.slew_limit_v_per_s = a.get_or<double>("slew_limit_v_per_s", m.slew_limit_v_per_s, {0, 1e6});
  auto& tp = c.loop.time_proportioning;
  if (auto t = a.optional_table("time_proportioning")) {
    tp.drive_voltage_v = t->get_or<double>("drive_voltage_v", tp.drive_voltage_v, {0, 48, true, false});
    tp.slew_rate_pct_per_s = t->get_or<double>("slew_rate_pct_per_s", tp.slew_rate_pct_per_s, Range::positive());
    tp.min_pulse_s = t->get_or<double>("min_pulse_s", tp.min_pulse_s, Range::non_negative());
    tp.resolution_pct = t->get_or<double>("resolution_pct", tp.resolution_pct, Range::non_negative());
    tp.initial_aperture_pct = t->get_or<double>("initial_aperture_pct", tp.initial_aperture_pct, {0, 100});
  }
  checked(a, "", [&] {
    control::MotorVoltageShaper p1(m);
    control::TimeProportioningShaper p2(tp);
    return 0;
  });
}

void read_gain_bands(const ConfigView& v, std::string_view key, std::vector<control::GainBand>& out) {
  const auto rows = v.array_of_tables(key);
  if (rows.empty()) return;  // keep the defaults (000 Table 3)
  out.clear();
  std::vector<double> points;
  for (const ConfigView& r : rows) {
    control::GainBand b{};
    b.p_from_bar = r.require<double>("p_from_bar", Range::non_negative());
    b.p_to_bar = r.require<double>("p_to_bar", Range::non_negative());
    b.gains.kp = r.require<double>("kp", {-1e4, 1e4});
    b.gains.ti_s = get_ti(r, "ti_s", 1.0);
    b.gains.td_s = r.get_or<double>("td_s", 0.0, Range::closed(0, 100));
    b.model.k = r.get_or<double>("model_k", std::nan(""));
    b.model.tau_s = r.get_or<double>("model_tau_s", std::nan(""));
    b.model.delay_s = r.get_or<double>("model_delay_s", std::nan(""));
    if (b.p_from_bar == b.p_to_bar) r.fail("p_to_bar", "band is empty (p_from_bar == p_to_bar)");
    points.push_back(0.5 * (b.p_from_bar + b.p_to_bar));
    out.push_back(b);
  }
  // Operating points (band centres) in file order must be strictly monotonic, either way.
  if (points.size() >= 2) {
    require_strictly_monotonic(v, key, points,
                               points[1] > points[0] ? Monotonic::Increasing : Monotonic::Decreasing,
                               "gain schedule operating points", "p_from_bar");
  }
}

void read_controllers(const ConfigView& root, RigConfig& c) {
  const ConfigView v = root.table("controller");
  auto& cc = c.controllers;
  cc.active = v.get_enum("active", {"pi", "pi-split", "gain-scheduled", "fuzzy-pid", "pid", "smc1", "smc2"}, "smc2");
  const double dt = 1.0 / c.loop_rate_hz;

  if (auto t = v.optional_table("pi")) {
    cc.pi.output_kind = output_kind(*t, cc.pi.output_kind);
    control::PidParams p{.kp = cc.pi.kp, .ti_s = cc.pi.ti_s, .td_s = 0.0, .derivative_filter_n = 10,
                         .setpoint_weight = cc.pi.setpoint_weight, .u_min = cc.pi.u_min,
                         .u_max = cc.pi.u_max, .anti_windup = cc.pi.anti_windup,
                         .tracking_time_s = cc.pi.tracking_time_s};
    p.kp = t->get_or<double>("kp", p.kp, {-1e4, 1e4});
    p.ti_s = get_ti(*t, "ti_s", p.ti_s);
    p.setpoint_weight = t->get_or<double>("setpoint_weight", p.setpoint_weight, {0, 1});
    p.u_min = t->get_or<double>("u_min", p.u_min, {-1e3, 1e3});
    p.u_max = t->get_or<double>("u_max", p.u_max, {-1e3, 1e3});
    p.anti_windup = anti_windup(*t, p.anti_windup);
    p.tracking_time_s = t->get_or<double>("tracking_time_s", p.tracking_time_s, {0, 100});
    if (p.u_max <= p.u_min) t->fail("u_max", "must be above u_min");
    cc.pi.kp = p.kp; cc.pi.ti_s = p.ti_s; cc.pi.setpoint_weight = p.setpoint_weight;
    cc.pi.u_min = p.u_min; cc.pi.u_max = p.u_max; cc.pi.anti_windup = p.anti_windup;
    cc.pi.tracking_time_s = p.tracking_time_s;
    cc.pi.track_applied_command = t->get_or<bool>("track_applied_command", cc.pi.track_applied_command);
    checked(*t, "", [&] { control::PiController probe(cc.pi); return 0; });
  }
  if (auto t = v.optional_table("pid")) {
    auto& q = cc.pid;
    q.output_kind = output_kind(*t, q.output_kind);
    control::PidParams p{.kp = q.kp, .ti_s = q.ti_s, .td_s = q.td_s,
                         .derivative_filter_n = q.derivative_filter_n,
                         .setpoint_weight = q.setpoint_weight, .u_min = q.u_min, .u_max = q.u_max,
                         .anti_windup = q.anti_windup, .tracking_time_s = q.tracking_time_s};
    read_pid(*t, p);
    q.kp = p.kp; q.ti_s = p.ti_s; q.td_s = p.td_s; q.derivative_filter_n = p.derivative_filter_n;
    q.setpoint_weight = p.setpoint_weight; q.u_min = p.u_min; q.u_max = p.u_max;
    q.anti_windup = p.anti_windup; q.tracking_time_s = p.tracking_time_s;
    q.track_applied_command = t->get_or<bool>("track_applied_command", q.track_applied_command);
    checked(*t, "", [&] { control::PidController probe(q); return 0; });
  }
  if (auto t = v.optional_table("pi_split")) {
    auto& q = cc.pi_split;
    q.output_kind = output_kind(*t, q.output_kind);
    read_pid(t->table("opening"), q.split.opening);
    read_pid(t->table("closing"), q.split.closing);
    q.split.ramp_time_s = t->get_or<double>("ramp_time_s", q.split.ramp_time_s, {0, 60});
    q.split.switch_deadband_bar =
        t->get_or<double>("switch_deadband_bar", q.split.switch_deadband_bar, {0, 10});
    q.track_applied_command = t->get_or<bool>("track_applied_command", q.track_applied_command);
    checked(*t, "", [&] { control::SplitPiController probe(q); return 0; });
  }
  if (auto t = v.optional_table("gain_scheduled")) {
    auto& q = cc.gain_scheduled;
    q.output_kind = output_kind(*t, q.output_kind);
    q.schedule.lookup = t->get_enum("lookup", {"nearest_band", "interpolated"}, "nearest_band") ==
                                "nearest_band"
                            ? control::ScheduleLookup::NearestBand
                            : control::ScheduleLookup::Interpolated;
    read_gain_bands(*t, "opening", q.schedule.opening);
    read_gain_bands(*t, "closing", q.schedule.closing);
    q.ramp_time_s = t->get_or<double>("ramp_time_s", q.ramp_time_s, {0, 60});
    q.switch_deadband_bar = t->get_or<double>("switch_deadband_bar", q.switch_deadband_bar, {0, 10});
    q.u_min = t->get_or<double>("u_min", q.u_min, {-1e3, 1e3});
    q.u_max = t->get_or<double>("u_max", q.u_max, {-1e3, 1e3});
    if (q.u_max <= q.u_min) t->fail("u_max", "must be above u_min");
    q.anti_windup = anti_windup(*t, q.anti_windup);
    q.tracking_time_s = t->get_or<double>("tracking_time_s", q.tracking_time_s, {0, 100});
    q.track_applied_command = t->get_or<bool>("track_applied_command", q.track_applied_command);
    // Optional static-map feedforward (absent = off): both arrays or neither.
    q.feedforward.aperture_pct = t->get_array_or<double>("feedforward_aperture_pct", {}, {0, 100});
    q.feedforward.pressure_bar = t->get_array_or<double>("feedforward_pressure_bar", {}, Range::non_negative());
    checked(*t, "feedforward_pressure_bar", [&] { control::StaticMapFeedforward probe(q.feedforward); return 0; });
    checked(*t, "", [&] { control::GainScheduledController probe(q); return 0; });
  }
  if (auto t = v.optional_table("fuzzy_pid")) {
    auto& q = cc.fuzzy_pid;
    q.output_kind = output_kind(*t, q.output_kind);
    q.u_min = t->get_or<double>("u_min", q.u_min, {-1e3, 1e3});
    q.u_max = t->get_or<double>("u_max", q.u_max, {-1e3, 1e3});
    if (q.u_max <= q.u_min) t->fail("u_max", "must be above u_min");
    q.reverse_acting = t->get_or<bool>("reverse_acting", q.reverse_acting);
    q.kc0 = t->get_or<double>("kc0", q.kc0, {0, 1e4});
    q.ti0_s = t->get_or<double>("ti0_s", q.ti0_s, Range::positive());
    q.td0_s = t->get_or<double>("td0_s", q.td0_s, Range::non_negative());
    q.g_e_per_bar = t->get_or<double>("g_e_per_bar", q.g_e_per_bar, Range::positive());
    q.g_ec_s_per_bar = t->get_or<double>("g_ec_s_per_bar", q.g_ec_s_per_bar, Range::positive());
    q.g_kc = t->get_or<double>("g_kc", q.g_kc, Range::non_negative());
    q.g_ti_s = t->get_or<double>("g_ti_s", q.g_ti_s, Range::non_negative());
    q.g_td_s = t->get_or<double>("g_td_s", q.g_td_s, Range::non_negative());
    q.update_threshold_fraction =
        t->get_or<double>("update_threshold_fraction", q.update_threshold_fraction, {0, 1});
    q.tuner_period_s = t->get_or<double>("tuner_period_s", q.tuner_period_s, {dt, 10});
    q.pid_period_s = t->get_or<double>("pid_period_s", q.pid_period_s, {0, 10});
    q.derivative_filter_n = t->get_or<double>("derivative_filter_n", q.derivative_filter_n, {1, 1000});
    q.surface.centroid_resolution = static_cast<int>(
        t->get_or<int64_t>("centroid_resolution", q.surface.centroid_resolution, {50, 10000}));
    c.fuzzy_preload = t->get_or<bool>("preload", c.fuzzy_preload);
  }
  const control::NozzleModel nozzle = control::make_nozzle_model(c.loop.setpoint.nozzle_size);
  const double k_n = nozzle.q_ref_lpm / std::sqrt(nozzle.p_ref_bar * 1e5);  // L/min per √Pa
  if (auto t = v.optional_table("smc1")) read_smc(*t, cc.smc1, dt, k_n);
  if (auto t = v.optional_table("smc2")) read_smc(*t, cc.smc2, dt, k_n);
  if (cc.active == "fuzzy-pid") c.fuzzy_preload = true;
}

// [section_compensation]: shared by every law. Its valve model defaults to the identified one the
// sliding-mode law 2 table carries (map, balance, K_m, c0, ĥ per direction: what spray-tune
// writes), so a tuned rig needs no second copy; each key can be set here instead.
void read_section_compensation(const ConfigView& root, RigConfig& c) {
  auto& l = c.loop;
  const control::SlidingModeParams& id = c.controllers.smc2;
  auto& cp = l.compensation;
  l.compensation_angle_map = id.map;
  l.compensation_balance = id.sections;
  l.motion.k_m_deg_per_vs = id.observer.k_m_deg_per_vs;
  l.motion.c0_v = id.observer.c0_v;
  cp.delay_raise_s = id.observer.follow_direction ? id.observer.h_hat_open_s : id.observer.h_hat_s;
  cp.delay_lower_s = id.observer.follow_direction ? id.observer.h_hat_close_s : id.observer.h_hat_s;
  l.compensation_uses_aperture_map = l.actuator == ActuatorKind::TimeProportioning;
  l.compensation_aperture_map = c.controllers.gain_scheduled.feedforward;
  const auto t = root.optional_table("section_compensation");
  if (!t) {
    cp.enabled = false;
    return;
  }
  const ConfigView& v = *t;
  cp.enabled = v.get_or<bool>("enabled", cp.enabled);
  cp.max_lead_s = v.get_or<double>("max_lead_s", cp.max_lead_s, Range::closed(0, 2));
  cp.ceiling_bar = v.get_or<double>("ceiling_bar", cp.ceiling_bar, Range::positive());
  // -1: not told, the daemon measures the section valves ([section_valves]).
  const double told_s = v.get_or<double>("section_switch_s", cp.section_switch_s, Range::closed(-1, 5));
  if (told_s < 0.0 && told_s != -1.0) v.fail("section_switch_s", "must be -1 (not told) or in [0, 5]");
  l.section_timing.told_total_s = told_s;
  cp.section_switch_s = std::max(told_s, 0.0);
  cp.delay_raise_s = v.get_or<double>("delay_raise_s", cp.delay_raise_s, Range::closed(0, 5));
  cp.delay_lower_s = v.get_or<double>("delay_lower_s", cp.delay_lower_s, Range::closed(0, 5));
  cp.handback_s = v.get_or<double>("handback_s", cp.handback_s, Range::closed(0, 2));
  // section valves: the plan takes the return valve at its plausible worst (robustness corners)
  cp.delay_margin_frac = 0.01 * v.get_or<double>("return_delay_margin_pct", 20.0, Range::closed(0, 100));
  cp.speed_margin_frac = 0.01 * v.get_or<double>("return_speed_margin_pct", 20.0, Range::closed(0, 90));
  l.motion.k_m_deg_per_vs = v.get_or<double>("k_m_deg_per_vs", l.motion.k_m_deg_per_vs, Range::positive());
  l.motion.c0_v = v.get_or<double>("c0_v", l.motion.c0_v, Range::non_negative());
  l.motion.feedforward_voltage_v =
      v.get_or<double>("feedforward_voltage_v", l.motion.feedforward_voltage_v, Range::positive());
  auto& m = l.compensation_angle_map;
  m.alpha_sqrtpa_per_deg = v.get_or<double>("map_alpha", m.alpha_sqrtpa_per_deg);
  m.beta_sqrtpa = v.get_or<double>("map_beta", m.beta_sqrtpa);
  m.gamma_deg = v.get_or<double>("map_gamma", m.gamma_deg);
  auto& am = l.compensation_aperture_map;
  am.aperture_pct = v.get_array_or<double>("map_aperture_pct", am.aperture_pct, {0, 100});
  am.pressure_bar = v.get_array_or<double>("map_pressure_bar", am.pressure_bar, Range::non_negative());
  auto& b = l.compensation_balance;
  b.pump_flow_lpm = v.get_or<double>("pump_flow_lpm", b.pump_flow_lpm, {0, 1e4});
  b.nominal_nozzles =
      static_cast<int>(v.get_or<int64_t>("nominal_nozzles", b.nominal_nozzles, {1, 100000}));
  // instant section changes: the return valve's delay learnt from each change's pressure onset
  cp.learn_delay = v.get_or<bool>("learn_return_delay", true);
  if (cp.ceiling_bar >= c.supervisor.soft_limit_bar)
    v.fail("ceiling_bar", "must be below supervisor.soft_limit_bar, or a planned move trips it");
  checked(v, "", [&] {
    (void)make_actuator(l);
    (void)make_section_compensator(l);
    return 0;
  });
}

// [valve_monitor]: a valve that is driven but does not move (control/valve_response_monitor.hpp).
// Its valve model is the identified one [controller.smc2] carries (K_m, c0, c1, map, balance:
// what spray-tune writes); K_m and the dead zone can be set here instead. Its response delays
// default to that law's delay bound h_max with its uncertainty plus the filters' lag (longest),
// and its shortest delay estimate less that uncertainty (shortest); its
// hold-off after a section change to the section valves' switching time
// ([section_compensation] section_switch_s) plus that delay. Motor-voltage valves (Rig A) only.
void read_valve_monitor(const ConfigView& root, RigConfig& c) {
  auto& l = c.loop;
  auto& m = l.valve_monitor;
  const control::SlidingModeParams& id = c.controllers.smc2;
  m.k_m_deg_per_vs = id.observer.k_m_deg_per_vs;
  m.c0_v = id.observer.c0_v;
  m.c1_v = id.observer.c1_v;
  m.map = id.map;
  m.sections = id.sections;
  constexpr double kFilterLagS = 0.05;  // notches + 8 Hz Butterworth: ~30 ms, rounded up
  const auto& o = id.observer;
  m.response_delay_s = o.h_max_s * (1.0 + o.delay_uncertainty_frac) + kFilterLagS;
  const double h_short = o.follow_direction ? std::min(o.h_hat_open_s, o.h_hat_close_s) : o.h_hat_s;
  m.response_delay_min_s = std::min(h_short * (1.0 - o.delay_uncertainty_frac), m.response_delay_s);
  const bool motor = l.actuator == ActuatorKind::MotorVoltage;
  l.valve_monitor_enabled = motor;
  const auto t = root.optional_table("valve_monitor");
  if (t) {
    const ConfigView& v = *t;
    l.valve_monitor_enabled = v.get_or<bool>("enabled", motor);
    if (l.valve_monitor_enabled && !motor)
      v.fail("enabled", "the valve monitor models a motor-voltage valve (actuator.kind = "
                        "\"motor_voltage\", Rig A) only");
    m.k_m_deg_per_vs = v.get_or<double>("k_m_deg_per_vs", m.k_m_deg_per_vs, Range::positive());
    m.c0_v = v.get_or<double>("c0_v", m.c0_v, Range::non_negative());
    m.c1_v = v.get_or<double>("c1_v", m.c1_v, Range::non_negative());
    m.model_margin_frac =
        v.get_or<double>("model_margin_pct", m.model_margin_frac * 100.0, {0, 100, false, true}) / 100.0;
    m.response_delay_s =
        v.get_or<double>("response_delay_ms", m.response_delay_s * 1e3, Range::closed(0, 10000)) / 1e3;
    m.response_delay_min_s =
        v.get_or<double>("response_delay_min_ms", m.response_delay_min_s * 1e3, Range::closed(0, 10000)) / 1e3;
    m.window_s = v.get_or<double>("window_ms", m.window_s * 1e3, {0, 60000, true, false}) / 1e3;
    m.min_travel_deg = v.get_or<double>("min_travel_deg", m.min_travel_deg, Range::positive());
    m.min_response_frac =
        v.get_or<double>("min_response_pct", m.min_response_frac * 100.0, {0, 100, false, true}) / 100.0;
    m.min_bar = v.get_or<double>("min_bar", m.min_bar, Range::non_negative());
    m.max_bar = v.get_or<double>("max_bar", m.max_bar, Range::positive());
    if (m.c0_v > m.c1_v) v.fail("c0_v", "the dead zone needs c0 <= c1 (002 eq. 2)");
    if (m.max_bar <= m.min_bar) v.fail("max_bar", "must be above min_bar");
    if (m.response_delay_min_s > m.response_delay_s)
      v.fail("response_delay_min_ms", "must be at most response_delay_ms");
  }
  m.hold_off_s = (l.section_timing.told_total_s >= 0.0 ? l.compensation.section_switch_s
                                                       : l.section_timing.prior_max_s) +
                 m.response_delay_s;
  if (l.valve_monitor_enabled) {
    checked(t ? *t : root, "", [&] {
      control::ValveResponseMonitor probe(m, 1.0 / c.loop_rate_hz);
      return 0;
    });
  }
}

// [section_valves]: each section valve's timing learnt online (control/section_timing_estimator.hpp,
// docs/section-valves.md). Absent: learning off, the told [section_compensation] time is used.
void read_section_valves(const ConfigView& root, RigConfig& c) {
  auto& l = c.loop;
  auto& p = l.section_timing;
  p.mismatch_deadline_s = static_cast<double>(c.supervisor.section_mismatch_ns) * 1e-9;
  p.feedback_period_s = c.sim.nodes.section_feedback_period_ms * 1e-3;
  const auto t = root.optional_table("section_valves");
  if (!t) {
    l.section_timing_enabled = false;
    return;
  }
  const ConfigView& v = *t;
  l.section_timing_enabled = v.get_or<bool>("learn", true);
  p.told_dead_s = v.get_or<double>("dead_time_s", p.told_dead_s, Range::closed(-1, 5));  // -1: not told
  if (p.told_dead_s < 0.0 && p.told_dead_s != -1.0) v.fail("dead_time_s", "must be -1 (not told) or in [0, 5]");
  p.prior_max_s = v.get_or<double>("prior_max_s", p.prior_max_s, {0, 10, true, false});
  p.dead_max_s = v.get_or<double>("dead_max_s", p.dead_max_s, Range::closed(0, 5));
  p.feedback_period_s = v.get_or<double>("feedback_period_ms", p.feedback_period_s * 1e3, Range::closed(0, 1000)) / 1e3;
  p.margin_frac = v.get_or<double>("margin_pct", p.margin_frac * 100.0, Range::closed(0, 100)) / 100.0;
  p.margin_s = v.get_or<double>("margin_ms", p.margin_s * 1e3, Range::closed(0, 5000)) / 1e3;
  p.blend = v.get_or<double>("blend", p.blend, {0, 1, true, false});
  p.mismatch_margin_frac =
      v.get_or<double>("mismatch_margin_pct", p.mismatch_margin_frac * 100.0, Range::closed(0, 1000)) / 100.0;
  p.mismatch_margin_s = v.get_or<double>("mismatch_margin_ms", p.mismatch_margin_s * 1e3, Range::closed(0, 10000)) / 1e3;
  p.slow_bound_s = v.get_or<double>("slow_bound_s", p.slow_bound_s, Range::closed(0, 10));
  p.slow_share = v.get_or<double>("slow_share_pct", p.slow_share * 100.0, Range::closed(0, 1000)) / 100.0;
  p.slow_min_s = v.get_or<double>("slow_min_s", p.slow_min_s, Range::closed(0, 10));
  l.section_instant_below_s = v.get_or<double>("instant_below_s", l.section_instant_below_s, Range::closed(0, 1));
  // Ramps followed on the measured valves' timing are re-timed from the pressure's response.
  l.compensation.retime_from_pressure = l.section_timing_enabled && v.get_or<bool>("retime", true);
  // Per section and direction, as spray-tune measures them; [] = not told per section.
  const std::size_t n_sections = l.nozzles_per_section.size();
  auto read_each = [&](const char* key, const char* what, double max_s, auto& told) {
    const auto each = v.get_array_or<double>(key, {}, Range::closed(0, max_s));
    if (each.empty()) return;
    if (each.size() != n_sections)
      v.fail(key, std::string("needs one ") + what + " per section (" + std::to_string(n_sections) +
                      ", as [nozzles] per_section), has " + std::to_string(each.size()));
    for (std::size_t i = 0; i < each.size() && i < told.size(); ++i) told[i] = each[i];
  };
  // command → end position
  read_each("open_s", "time", 10, p.told_open_s);
  read_each("close_s", "time", 10, p.told_close_s);
  // command → start of the ramp; [] = dead_time_s for all of them
  read_each("close_dead_s", "dead time", 5, p.told_close_dead_s);
  read_each("open_dead_s", "dead time", 5, p.told_open_dead_s);
  checked(v, "", [&] {
    control::SectionTimingEstimator probe(p, static_cast<int>(l.nozzles_per_section.size()));
    return 0;
  });
}

void read_dds(const ConfigView& root, RigConfig& c) {
  const ConfigView v = root.table("dds");
  auto& d = c.dds;
  d.enabled = v.get_or<bool>("enabled", d.enabled);
  d.domain_id = static_cast<uint32_t>(v.get_or<int64_t>("domain", d.domain_id, {0, 232}));
  d.network_interface = v.get_or<std::string>("interface", d.network_interface);
  d.telemetry_rate_hz = c.loop.telemetry_rate_hz;
  d.rig_id = v.get_or<std::string>("rig_id", c.rig_name);
  d.commands_enabled = v.get_or<bool>("commands_enabled", d.commands_enabled);
}

void read_rig_a(const ConfigView& v, sim::RigAParams& p) {
  p.k_m_deg_per_v_s = v.get_or<double>("k_m_deg_per_vs", p.k_m_deg_per_v_s, Range::positive());
  p.c0_v = v.get_or<double>("c0_v", p.c0_v, Range::non_negative());
  p.c1_v = v.get_or<double>("c1_v", p.c1_v, Range::non_negative());
  p.u_max_v = v.get_or<double>("u_max_v", p.u_max_v, Range::positive());
  p.angle_min_deg = v.get_or<double>("angle_min_deg", p.angle_min_deg);
  p.angle_max_deg = v.get_or<double>("angle_max_deg", p.angle_max_deg);
  p.initial_angle_deg = v.get_or<double>("initial_angle_deg", p.initial_angle_deg);
  p.delay_up_s = v.get_or<double>("delay_up_s", p.delay_up_s, Range::closed(0, 2));
  p.delay_down_s = v.get_or<double>("delay_down_s", p.delay_down_s, Range::closed(0, 2));
  p.alpha_sqrt_pa_per_deg = v.get_or<double>("map_alpha", p.alpha_sqrt_pa_per_deg);
  p.beta_sqrt_pa = v.get_or<double>("map_beta", p.beta_sqrt_pa);
  p.gamma_deg = v.get_or<double>("map_gamma", p.gamma_deg);
  p.pump_flow_lpm = v.get_or<double>("pump_flow_lpm", p.pump_flow_lpm, Range::positive());
  p.nominal_nozzles = static_cast<int>(v.get_or<int64_t>("nominal_nozzles", p.nominal_nozzles, {1, 1000}));
  p.p_max_bar = v.get_or<double>("check_valve_bar", p.p_max_bar, Range::positive());
  p.hose_tau_s = v.get_or<double>("hose_tau_s", p.hose_tau_s, Range::non_negative());
  const auto amps = v.get_array_or<double>("pulsation_amplitude_bar", {0.3, 0.1}, Range::non_negative());
  const auto freqs = v.get_array_or<double>("pulsation_frequency_hz", {23.0, 46.0}, Range::positive());
  if (amps.size() != freqs.size())
    v.fail("pulsation_frequency_hz", "needs as many entries as pulsation_amplitude_bar");
  p.noise.harmonics.clear();
  for (std::size_t i = 0; i < amps.size(); ++i) p.noise.harmonics.push_back({amps[i], freqs[i]});
  p.noise.sensor_sigma_bar = v.get_or<double>("sensor_noise_sigma_bar", p.noise.sensor_sigma_bar, Range::non_negative());
  checked(v, "", [&] { sim::validate(p); return 0; });
}

void read_rig_b(const ConfigView& v, sim::RigBParams& p) {
  auto rows = [&](std::string_view key, std::vector<sim::RigBTableRow>& out) {
    const auto t = v.array_of_tables(key);
    if (t.empty()) return;
    out.clear();
    for (const ConfigView& r : t) {
      sim::RigBTableRow row{};
      row.aperture_pct = r.require<double>("aperture_pct", Range::closed(0, 100));
      row.pressure_bar = r.require<double>("pressure_bar", Range::non_negative());
      row.gain_bar_per_pct = r.get_or<double>("k_bar_per_pct", sim::kTableMissing);
      row.delay_s = r.get_or<double>("delay_s", sim::kTableMissing, Range::non_negative());
      row.tau_s = r.get_or<double>("tau_s", sim::kTableMissing, Range::non_negative());
      out.push_back(row);
    }
  };
  rows("opening", p.opening);
  rows("closing", p.closing);
  p.pulse_s = v.get_or<double>("pulse_s", p.pulse_s, Range::positive());
  p.step_pct = v.get_or<double>("step_pct", p.step_pct, Range::positive());
  p.hold_threshold_v = v.get_or<double>("hold_threshold_v", p.hold_threshold_v, Range::positive());
  p.u_max_v = v.get_or<double>("u_max_v", p.u_max_v, Range::positive());
  p.initial_aperture_pct = v.get_or<double>("initial_aperture_pct", p.initial_aperture_pct, {0, 100});
  p.tau_scale = v.get_or<double>("tau_scale", p.tau_scale, {0, 10, true, false});
  const auto amps = v.get_array_or<double>("pulsation_amplitude_bar", {0.35}, Range::non_negative());
  const auto freqs = v.get_array_or<double>("pulsation_frequency_hz", {5.0}, Range::positive());
  if (amps.size() != freqs.size())
    v.fail("pulsation_frequency_hz", "needs as many entries as pulsation_amplitude_bar");
  p.noise.harmonics.clear();
  for (std::size_t i = 0; i < amps.size(); ++i) p.noise.harmonics.push_back({amps[i], freqs[i]});
  p.noise.sensor_sigma_bar = v.get_or<double>("sensor_noise_sigma_bar", p.noise.sensor_sigma_bar, Range::non_negative());
  checked(v, "", [&] { sim::validate(p); return 0; });
}

void read_sim(const ConfigView& root, RigConfig& c) {
  const ConfigView v = root.table("sim");
  auto& s = c.sim;
  s.plant = v.get_enum("plant", {"rig-a", "rig-b"}, "rig-a") == "rig-a" ? sim::PlantKind::RigA : sim::PlantKind::RigB;
  s.seed = static_cast<uint64_t>(v.get_or<int64_t>("seed", 1, {0, 9.0e18}));
  s.default_speed_mps = v.get_or<double>("default_speed_mps", s.default_speed_mps, {0, 20});
  s.initial_pressure_bar = v.get_or<double>("initial_pressure_bar", -1.0, {-1, 100});
  const std::string src = v.get_enum("speed_source", {"wheel", "ground", "machine"}, "wheel");
  s.nodes.speed_source = src == "wheel"    ? can::SpeedSource::WheelBased
                         : src == "ground" ? can::SpeedSource::GroundBased
                                           : can::SpeedSource::MachineSelected;
  s.nodes.pressure_period_ms = static_cast<int>(v.get_or<int64_t>("pressure_period_ms", 1, {1, 1000}));
  s.nodes.speed_period_ms = static_cast<int>(v.get_or<int64_t>("speed_period_ms", 100, {1, 10000}));
  s.nodes.valve_command_timeout_ms = c.io.valve.command_timeout_ms;
  // The simulated boom is the boom the [nozzles] table describes.
  sim::BoomLayout boom{};
  boom.nozzles_per_section = c.loop.nozzles_per_section;
  boom.nozzle_q_ref_lpm = control::make_nozzle_model(c.loop.setpoint.nozzle_size).q_ref_lpm;
  boom.nozzle_p_ref_bar = 3.0;
  boom.nozzle_spacing_m = c.loop.setpoint.spacing_m;
  // Section valves' switching time (rigs.md, 0 = instant), and the threshold the report's actuator
  // figures count the motor as driven above: the daemon's dead zone c0 ([controller.smc2] c0_v)
  // for a motor valve; every pulse of a time-proportioning valve.
  boom.section_switch_s = v.get_or<double>("section_switch_s", 0.0, {0, 10});
  // [sim.section_valves]: the section valves as they are (sim/section_valves.hpp).
  if (auto t = v.optional_table("section_valves")) {
    const ConfigView& sv = *t;
    const std::size_t n = boom.nozzles_per_section.size();
    double mean_s = sv.get_or<double>("mean_s", -1.0, {-1, 10});  // -1: sim.section_switch_s
    if (mean_s < 0.0 && mean_s != -1.0) sv.fail("mean_s", "must be -1 (sim.section_switch_s) or in [0, 10]");
    if (mean_s < 0.0) mean_s = boom.section_switch_s;
    const double spread = sv.get_or<double>("spread_pct", 0.0, {0, 100}) / 100.0;
    const double open_factor = sv.get_or<double>("open_factor", 1.0, {0, 10});
    const auto seed = static_cast<uint64_t>(sv.get_or<int64_t>("seed", static_cast<int64_t>(s.seed), {0, 9.0e18}));
    if (spread > 0.0 || open_factor != 1.0 || mean_s != boom.section_switch_s)
      sim::spread_section_times(boom, mean_s, spread, open_factor, seed);
    boom.section_open_s = sv.get_array_or<double>("open_s", boom.section_open_s, {0, 10});
    boom.section_close_s = sv.get_array_or<double>("close_s", boom.section_close_s, {0, 10});
    if (!boom.section_open_s.empty() && boom.section_open_s.size() != n)
      sv.fail("open_s", "needs one time per section of [nozzles] per_section");
    if (!boom.section_close_s.empty() && boom.section_close_s.size() != n)
      sv.fail("close_s", "needs one time per section of [nozzles] per_section");
    boom.section_dead_time_s = sv.get_or<double>("dead_time_s", 0.0, {0, 5});
    boom.section_drift_factor = sv.get_or<double>("drift_factor", 1.0, {0.1, 10});
    boom.section_drift_over_s = sv.get_or<double>("drift_over_s", 0.0, {0, 1e6});
  }
  s.actuator_driven_threshold_v =
      c.loop.actuator == ActuatorKind::MotorVoltage ? c.controllers.smc2.observer.c0_v : 0.0;
  s.rig_a.boom = boom;
  s.rig_b.boom = boom;
  if (auto t = v.optional_table("rig_a")) read_rig_a(*t, s.rig_a);
  if (auto t = v.optional_table("rig_b")) read_rig_b(*t, s.rig_b);
  // The simulated nodes speak the daemon's message set.
  s.nodes.pressure = c.io.pressure;
  s.nodes.speed = c.io.speed;
  s.nodes.valve = c.io.valve;
  s.nodes.sections = c.io.sections;
}

// [speed_fusion]: wheel + ground-based speed (control/speed_fusion.hpp). The set point's filter on
// the fused speed is [setpoint]'s with its own play, steady-model q and frame noise: the fused
// speed has no soil noise left to hide.
void read_speed_fusion(const ConfigView& root, RigConfig& c) {
  auto& l = c.loop;
  auto& f = l.speed_fusion;
  l.fused_speed_filter = l.speed_filter;
  auto& ff = l.fused_speed_filter;
  ff.play_mps = 0.0;
  ff.steady_q = 0.0;
  ff.measurement_noise_mps = 0.01;
  l.fused_late_speed_filter = ff;
  l.fused_late_speed_filter.measurement_noise_mps = 0.03;
  const auto t = root.optional_table("speed_fusion");
  if (!t) return;
  const ConfigView& v = *t;
  l.speed_fusion_enabled = v.get_or<bool>("enabled", l.speed_fusion_enabled);
  f.wheel_calibration = v.get_or<double>("wheel_calibration", f.wheel_calibration, {0.5, 2});
  f.wheel_sigma_mps = v.get_or<double>("wheel_sigma_mps", f.wheel_sigma_mps, {0, 5, true, false});
  f.ground_sigma_frac = v.get_or<double>("ground_sigma_pct", f.ground_sigma_frac * 100, {0, 50}) / 100;
  f.ground_sigma_floor_mps =
      v.get_or<double>("ground_sigma_floor_mps", f.ground_sigma_floor_mps, {0, 5, true, false});
  f.jerk_psd = v.get_or<double>("jerk_psd", f.jerk_psd, {0, 1e4, true, false});
  f.slip_q_per_m = v.get_or<double>("slip_q_per_m", f.slip_q_per_m, {0, 1});
  f.initial_slip_sigma = v.get_or<double>("initial_slip_sigma", f.initial_slip_sigma, {0, 1, true, false});
  f.min_speed_mps = v.get_or<double>("min_speed_mps", f.min_speed_mps, {0, 20});
  f.dropout_warn_s = v.get_or<double>("dropout_warn_s", f.dropout_warn_s, {0, 3600, true, false});
  f.disagreement_bound =
      v.get_or<double>("disagreement_pct", f.disagreement_bound * 100, {0, 100, true, false}) / 100;
  f.disagreement_confirm_s = v.get_or<double>("disagreement_confirm_s", f.disagreement_confirm_s, {0, 60});
  f.disagreement_clear_s = v.get_or<double>("disagreement_clear_s", f.disagreement_clear_s, {0, 60});
  l.ground_based_latency_s = v.get_or<double>("ground_based_latency_s", l.ground_based_latency_s, {0, 2});
  l.machine_selected_latency_s =
      v.get_or<double>("machine_selected_latency_s", l.machine_selected_latency_s, {0, 2});
  l.machine_selected_sigma_mps =
      v.get_or<double>("machine_selected_sigma_mps", l.machine_selected_sigma_mps, {0, 5});
  ff.play_mps = v.get_or<double>("setpoint_play_mps", ff.play_mps, {0, 1});
  ff.steady_q = v.get_or<double>("setpoint_steady_q", ff.steady_q, {0, 100});
  ff.measurement_noise_mps =
      v.get_or<double>("setpoint_noise_mps", ff.measurement_noise_mps, {0, 10, true, false});
  // coloured wheel noise, manoeuvres; the set point's filter for a late ground source
  f.wheel_noise_tau_s = v.get_or<double>("wheel_noise_tau_s", f.wheel_noise_tau_s, {0, 10});
  f.manoeuvre_nis = v.get_or<double>("manoeuvre_nis", f.manoeuvre_nis, {0, 1e3});
  f.manoeuvre_accel_mps2 = v.get_or<double>("manoeuvre_accel_mps2", f.manoeuvre_accel_mps2, {0, 10});
  f.knot_llr = v.get_or<double>("knot_llr", f.knot_llr, {0, 1e3});
  f.knot_window_s = v.get_or<double>("knot_window_s", f.knot_window_s, {0, 3, true, false});
  f.wandering_jerk_psd = v.get_or<double>("wandering_jerk_psd", f.wandering_jerk_psd, {0, 1e4});
  f.model_forgetting = v.get_or<double>("model_forgetting", f.model_forgetting, {0, 1, true, true});
  f.wheel_bridges_latency = v.get_or<bool>("wheel_bridges_latency", f.wheel_bridges_latency);
  l.fused_late_speed_filter = ff;  // the same, but for its frame noise
  l.fused_late_speed_filter.measurement_noise_mps =
      v.get_or<double>("setpoint_late_noise_mps", 0.03, {0, 10, true, false});
  // the set point's preview lead on the fusion's acceleration
  l.fused_lead_on_fusion_accel =
      v.get_or<bool>("setpoint_lead_on_fusion_accel", l.fused_lead_on_fusion_accel);
  // the slip predicted over a ground silence
  f.dropout_slip_correlation_m =
      v.get_or<double>("dropout_slip_correlation_m", f.dropout_slip_correlation_m, {0, 1e5});
  f.dropout_slip_sigma = v.get_or<double>("dropout_slip_sigma", f.dropout_slip_sigma, {0, 1});
  f.slip_mean_distance_m =
      v.get_or<double>("slip_mean_distance_m", f.slip_mean_distance_m, {0, 1e6, true, false});
  // a diagnosis in simulation: part of the set point's fused speed from the truth
  const std::string truth = v.get_enum("diagnosis_truth", {"none", "lead_accel", "speed", "knots"}, "none");
  using Truth = ControlLoopConfig::SpeedTruth;
  l.speed_truth = truth == "lead_accel" ? Truth::LeadAccel
                  : truth == "speed"    ? Truth::Speed
                  : truth == "knots"    ? Truth::Knots
                                        : Truth::None;
  checked(v, "", [&] {
    control::SpeedFusionBank probe(f);
    control::SpeedFilter probe2(ff);
    control::SpeedFilter probe3(l.fused_late_speed_filter);
    return 0;
  });
}

}  // namespace

RigConfig load_rig_config(const ConfigDocument& doc) {
  RigConfig c{};
  const ConfigView root = doc.root();
  c.source = doc.source_name();
  c.identity = doc.identity();
  const ConfigView rig = root.table("rig");
  c.rig_name = rig.require<std::string>("name");
  (void)rig.get_or<std::string>("description", "");
  const std::string dir = std::filesystem::path(doc.source_name()).parent_path().string();
  read_loop(root, c);
  read_can(root, c, dir.empty() ? "." : dir);
  read_process(root, c);
  read_controllers(root, c);
  c.supervisor = load_supervisor_config(root.table("supervisor"));
  read_section_compensation(root, c);
  read_section_valves(root, c);
  read_valve_monitor(root, c);
  read_dds(root, c);
  read_sim(root, c);
  read_speed_fusion(root, c);
  c.io.sections.section_count = static_cast<int>(c.loop.nozzles_per_section.size());
  c.sim.nodes.sections = c.io.sections;
  doc.check_no_unknown_keys();
  return c;
}

}  // namespace spray::daemon
