#include "spray/daemon/run_report.hpp"

#include "spray/daemon/control_loop.hpp"
#include "spray/daemon/cosimulation.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace spray::daemon {
namespace {

nlohmann::json opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json latency_json(const LatencyHistogram& h) {
  auto us = [](int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  // benchmarks.md asks for a histogram beside the percentiles: non-empty buckets only.
  auto histogram = nlohmann::json::array();
  for (std::size_t i = 0; i < h.bucket_count(); ++i)
    if (h.bucket_value(i) != 0)
      histogram.push_back({{"lower_us", us(h.bucket_lower_ns(i))}, {"count", h.bucket_value(i)}});
  return {{"samples", h.count()},
          {"p50", us(h.percentile_ns(0.5))},
          {"p99", us(h.percentile_ns(0.99))},
          {"p999", us(h.percentile_ns(0.999))},
          {"max", us(h.max_ns())},
          {"histogram", std::move(histogram)}};
}

nlohmann::json control_json(const sim::MetricsReport& m) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : m.steps) {
    steps.push_back({{"t_s", s.t_start_s},
                     {"from_bar", s.from_bar},
                     {"to_bar", s.to_bar},
                     {"settling_s", opt(s.settling_time_s)},
                     {"overshoot_pct", s.overshoot_pct},
                     {"steady_state_error_pct", s.steady_state_error_pct},
                     {"reversals_per_s_last_2s", finite_or_null(s.reversals_per_s_last_2s)}});
  }
  // Section changes against the operator's request (benchmarks.md "section change").
  nlohmann::json sections = nlohmann::json::array();
  for (const auto& c : m.sections) {
    sections.push_back({{"t_s", c.t_s},
                        {"from_mask", c.from_mask},
                        {"to_mask", c.to_mask},
                        {"speed_mps", c.speed_mps},
                        {"peak_deviation_pct", c.peak_deviation_pct},
                        {"recovery_s", opt(c.recovery_s)},
                        {"switch_offset_m", opt(c.switch_offset_m)},
                        {"switch_delay_s", opt(c.switch_delay_s)}});
  }
  // Actuator activity at the loop rate (benchmarks.md): reversals per second of spraying, total
  // variation and valve travel per second of the run; the travel is named by its unit (Rig A:
  // angle, Rig B: aperture).
  const auto& a = m.actuator;
  nlohmann::json actuator = nullptr;
  if (a.recorded) {
    actuator = {{"duration_s", a.duration_s},
                {"spraying_s", a.spraying_s},
                {"reversals", a.reversals},
                {"reversals_per_s", a.reversals_per_s},
                {"total_variation_v_per_s", a.total_variation_v_per_s}};
    actuator[a.position_unit == sim::PositionUnit::Degrees ? "valve_travel_deg_per_s"
                                                           : "valve_travel_pct_per_s"] =
        opt(a.valve_travel_per_s);
  }
  return {{"iae_bar_s", m.iae_bar_s},
          {"l2_bar", m.l2_bar},
          {"dose_error_pct", opt(m.dose_error_pct)},
          {"on_rate_distance_pct", opt(m.on_rate_distance_pct)},
          {"applied_volume_l", m.applied_volume_l},
          {"target_volume_l", m.target_volume_l},
          {"sprayed_distance_m", m.sprayed_distance_m},
          {"samples", m.samples},
          {"steps", steps},
          {"sections", sections},
          {"actuator", actuator}};
}

nlohmann::json make_run_report(const RunDescription& d, const RunResult& r,
                               const std::optional<sim::MetricsReport>& metrics) {
  nlohmann::json j;
  j["controller"] = d.controller;
  j["scenario"] = d.scenario;
  j["rig"] = d.rig;
  j["config"] = d.config_identity;
  j["mode"] = d.mode;
  j["time"] = d.time_mode;
  j["duration_s"] = d.duration_s;
  j["wall_s"] = d.wall_s;
  j["realtime_factor"] = d.wall_s > 0 ? d.duration_s / d.wall_s : 0.0;
  if (metrics) j["control"] = control_json(*metrics);
  j["loop"] = {{"cycles", r.cycles},
               {"overruns", r.overruns},
               {"skipped", r.skipped},
               {"max_overrun_streak", r.max_overrun_streak},
               {"heap_allocations", r.loop_heap_allocations},
               {"wakeup_latency_us", latency_json(r.wake_latency)},
               {"cycle_work_us", latency_json(r.work_time)},
               {"cpu_pct", d.cpu_pct},
               {"max_rss_kib", d.max_rss_kib},
               {"vm_lck_kib", d.vm_lck_kib},
               {"stack_used_kib", r.stack_used_bytes < 0 ? nlohmann::json(nullptr)
                                                         : nlohmann::json(static_cast<double>(r.stack_used_bytes) / 1024.0)},
               {"sensor_to_command_us", latency_json(r.sensor_to_command)},
               {"telemetry_dropped", d.telemetry_dropped}};
  j["rt"] = {{"requested", r.rt.enabled},
             {"sched_fifo", r.rt.fifo},
             {"priority", r.rt.priority},
             {"cpu", r.rt.cpu},
             {"memory_locked", r.rt.memory_locked},
             {"lock_on_fault", r.rt.lock_on_fault},
             {"working_set_locked_kib", r.rt.working_set_locked_bytes / 1024},
             {"cpu_dma_latency_us", r.rt.cpu_dma_latency_us},
             {"warnings", r.rt.warnings}};
  return j;
}

void write_json_file(const std::string& path, const nlohmann::json& j) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write report: " + std::strerror(errno));
  f << j.dump(2) << '\n';
  if (!f) throw std::runtime_error(path + ": write failed");
}

// speed fusion
nlohmann::json speed_json(const ControlLoop& loop, const SimCoSimulation* simulation) {
  const control::SpeedFusionState& f = loop.speed_fusion().state();
  const control::WheelCalibrationLearner& c = loop.wheel_calibration();
  nlohmann::json j = {
      {"fusion_active", f.ground_seen},
      {"ground_source", control::to_string(f.ground_source)},
      {"slip_estimate_pct", 100.0 * f.slip},
      {"wheel_factor", f.wheel_factor},
      {"wheel_factor_sigma", f.wheel_factor_sigma},
      {"ground_updates", f.ground_updates},
      {"ratio_updates", f.ratio_updates},
      {"knots", f.knots},
      {"straight_weight", f.straight_weight},
      {"ratio_rejected", f.ratio_rejected},
      {"wheel_calibration_learnt",
       {{"factor", c.ground_distance_m() > 0.0 ? nlohmann::json(c.factor()) : nlohmann::json()},
        {"ground_distance_m", c.ground_distance_m()},
        {"wheel_distance_m", c.wheel_distance_m()},
        {"done", c.done()}}},
      {"status", {{"published", loop.speed_status_trace().published},
                  {"with_dropout_warning", loop.speed_status_trace().dropout},
                  {"with_disagreement", loop.speed_status_trace().disagreement}}}};
  if (simulation != nullptr) {
    const sim::SpeedFiguresReport r = simulation->speed_figures().report();
    j["slip_pct"] = {{"mean", r.slip_mean_pct}, {"min", r.slip_min_pct}, {"max", r.slip_max_pct}};
    j["setpoint_speed_error_pct"] = {{"mean", r.speed_error_mean_pct},
                                     {"p95", r.speed_error_p95_pct}};
    j["spraying_distance_m"] = r.spraying_distance_m;
    nlohmann::json w = nlohmann::json::array();
    for (const auto& x : r.windows)
      w.push_back({{"kind", x.window.kind},
                   {"t_s", x.window.t_s},
                   {"duration_s", x.window.duration_s},
                   {"dose_error_pct", x.dose_error_pct},
                   {"max_speed_error_pct", x.max_speed_error_pct},
                   {"mean_speed_error_pct", x.mean_speed_error_pct},
                   {"dropout_warning", x.dropout_warning},
                   {"disagreement", x.disagreement},
                   {"slip_drift_pct", x.slip_drift_pct},
                   // speed fusion: the floor with the fusion's f̂ held from the window's start
                   {"held_estimate_error_pct", finite_or_null(x.held_estimate_error_pct)},
                   // speed fusion: the floor of the slip model's predictor from the exact slip
                   {"ou_predictor_floor_pct", finite_or_null(x.ou_predictor_floor_pct)},
                   {"estimate_error_pct", finite_or_null(x.estimate_error_pct)}});
    j["windows"] = w;
    // speed estimate's error: the set point's RMS; the fusion's own, before the set point's filter
    j["setpoint_speed_error_pct"]["rms"] = r.speed_error_rms_pct;
    const auto num = finite_or_null;
    j["fused_speed_error_pct"] = {{"mean", num(r.fused_error_mean_pct)},
                                  {"rms", num(r.fused_error_rms_pct)},
                                  {"p95", num(r.fused_error_p95_pct)}};
  }
  return j;
}

}  // namespace spray::daemon
