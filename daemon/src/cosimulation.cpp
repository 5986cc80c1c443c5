#include "spray/daemon/cosimulation.hpp"

#include <algorithm>
#include <cmath>

namespace spray::daemon {

void ScenarioOperator::drive(double t_s, ControlLoop& loop) noexcept {
  const sim::ScenarioSample s = player_.at(t_s);
  using K = OperatorCommand::Kind;
  auto send = [&](K kind, double value, SectionMask mask = 0) {
    OperatorCommand c{};
    c.kind = kind;
    c.value = value;
    c.sections_mask = mask;
    c.sequence = ++seq_;
    loop.apply(c);
  };
  const bool manual = std::isfinite(s.p_set_bar);
  const bool was_manual = !first_ && std::isfinite(prev_.p_set_bar);
  if (manual && (first_ || !was_manual || s.p_set_bar != prev_.p_set_bar))
    send(K::ManualPressure, s.p_set_bar);
  if (!manual && std::isfinite(s.target_rate_l_per_ha) &&
      (first_ || was_manual || s.target_rate_l_per_ha != prev_.target_rate_l_per_ha))
    send(K::TargetRate, s.target_rate_l_per_ha);
  // The scenario's "all sections" is every bit; narrow it to the boom's sections, since
  // apply() rejects masks that name sections the boom does not have.
  if (first_ || s.sections != prev_.sections) send(K::Sections, 0.0, s.sections & loop.valid_sections_mask());
  if (first_ || s.spray_on != prev_.spray_on) send(K::SprayOnOff, s.spray_on ? 1.0 : 0.0);
  prev_ = s;
  first_ = false;
}

namespace {

// The marked windows of the speed figures: the scenario's ground dropouts and wheel spins.
std::vector<sim::SpeedWindow> speed_windows(const sim::Scenario* scenario) {
  std::vector<sim::SpeedWindow> w;
  if (scenario == nullptr) return w;
  for (const auto& d : scenario->radar.dropouts)
    if (scenario->radar.enabled) w.push_back({"radar_dropout", d.t_s, d.duration_s});
  for (const auto& d : scenario->gnss.dropouts)
    if (scenario->gnss.enabled) w.push_back({"gnss_dropout", d.t_s, d.duration_s});
  for (const auto& s : scenario->vehicle.spins) w.push_back({"wheel_spin", s.t_s, s.duration_s});
  return w;
}

}  // namespace

SimCoSimulation::SimCoSimulation(const sim::SimConfig& config, const can::DbcDatabase& db,
                                 can::VirtualCanBus& hub, const sim::Scenario* scenario,
                                 double duration_s, double dt_s)
    : hub_(hub),
      world_(config, db, hub.endpoint("rig-sim"), scenario, duration_s, dt_s),
      speed_(speed_windows(scenario), static_cast<std::size_t>(duration_s / dt_s) + 16),
      dt_s_(dt_s) {
  if (scenario != nullptr) operator_.emplace(*scenario);
  world_.set_hub(&hub);
}

void SimCoSimulation::before_cycle(int64_t now_ns, ControlLoop& loop) noexcept {
  hub_.set_time_ns(now_ns);
  if (script_) script_(world_.time_s(now_ns), world_);
  world_.step(now_ns);
  if (operator_) operator_->drive(world_.time_s(now_ns), loop);
  loop.set_truth(world_.plant().true_pressure_bar());
  // speed fusion diagnosis ([speed_fusion] diagnosis_truth): the true speed and its slope
  const double v = world_.vehicle().true_speed_mps();
  loop.set_speed_truth(v, (v - v_true_prev_mps_) / dt_s_);
  v_true_prev_mps_ = v;
}

void SimCoSimulation::after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept {
  const OperatorState& op = loop.operator_state();
  world_.record(now_ns, loop.last().p_set_bar, op.spray_on,
                op.manual ? std::nan("") : op.target_rate_lpha);
  // speed figures, from the true ground speed
  sim::SpeedSample s{};
  s.t_s = world_.time_s(now_ns);
  s.dt_s = dt_s_;
  s.spraying = op.spray_on && world_.plant().effective_open_nozzles() > 0.0;
  s.true_mps = world_.vehicle().true_speed_mps();
  s.wheel_mps = world_.vehicle().wheel_speed_mps();
  s.wheel_factor = world_.vehicle().wheel_factor();
  s.setpoint_mps = loop.last().speed_for_setpoint_mps;
  s.nozzle_flow_lpm = world_.plant().nozzle_flow_lpm();
  s.open_nozzles = world_.plant().effective_open_nozzles();
  s.nozzle_spacing_m = world_.plant().boom().nozzle_spacing_m;
  s.target_rate_lpha = op.manual ? 0.0 : op.target_rate_lpha;
  s.dropout_warning = loop.last().speed_fusion.dropout_warning;
  s.disagreement = loop.last().speed_fusion.disagreement;
  s.fused_mps = loop.last().speed_fusion.ground_seen ? loop.last().speed_fusion.speed_mps : std::nan("");
  s.fused_wheel_factor =
      loop.last().speed_fusion.ground_seen ? loop.last().speed_fusion.wheel_factor : std::nan("");
  // speed fusion, slip predicted over a silence: the slip model, for its predictor's floor
  s.wheel_factor_mean = world_.vehicle().wheel_factor_mean();
  s.slip_correlation_m = world_.vehicle().slip_correlation_m();
  speed_.record(s);
}

ReplayBus::ReplayBus(std::vector<can::CandumpEntry> entries,
                     std::vector<can::MessageRef> own_messages, std::size_t send_capacity) {
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    return a.frame.timestamp_ns < b.frame.timestamp_ns;
  });
  for (const auto& e : entries) {
    const bool own = std::any_of(own_messages.begin(), own_messages.end(),
                                 [&](const can::MessageRef& m) { return m.matches(e.frame); });
    (own ? recorded_ : input_).push_back(e.frame);
  }
  sent_.reserve(send_capacity);
}

int64_t ReplayBus::first_timestamp_ns() const noexcept {
  int64_t t = input_.empty() ? 0 : input_.front().timestamp_ns;
  if (!recorded_.empty()) t = std::min(t, recorded_.front().timestamp_ns);
  return t;
}

int64_t ReplayBus::last_timestamp_ns() const noexcept {
  int64_t t = input_.empty() ? 0 : input_.back().timestamp_ns;
  if (!recorded_.empty()) t = std::max(t, recorded_.back().timestamp_ns);
  return t;
}

can::SendResult ReplayBus::send(const can::CanFrame& frame) {
  if (sent_.size() == sent_.capacity()) {
    ++send_overflow_;
    ++stats_.tx_dropped;
    return can::SendResult::Dropped;
  }
  can::CanFrame f = frame;
  f.timestamp_ns = now_ns_;
  sent_.push_back(f);
  ++stats_.tx_frames;
  return can::SendResult::Ok;
}

std::size_t ReplayBus::receive(std::span<can::CanFrame> out) {
  std::size_t n = 0;
  while (n < out.size() && next_ < input_.size() && input_[next_].timestamp_ns <= now_ns_) {
    out[n++] = input_[next_++];
  }
  stats_.rx_frames += n;
  return n;
}

ReplayCoSimulation::ReplayCoSimulation(ReplayBus& bus, const sim::Scenario* scenario,
                                       int64_t t0_ns)
    : bus_(bus), t0_ns_(t0_ns) {
  if (scenario != nullptr) operator_.emplace(*scenario);
}

void ReplayCoSimulation::before_cycle(int64_t now_ns, ControlLoop& loop) noexcept {
  bus_.set_time_ns(now_ns);
  if (operator_) operator_->drive(static_cast<double>(now_ns - t0_ns_) * 1e-9, loop);
}

void ReplayCoSimulation::after_cycle(int64_t, const ControlLoop&) noexcept {}

bool ReplayCoSimulation::finished(int64_t now_ns) const noexcept {
  return now_ns > bus_.last_timestamp_ns();
}

}  // namespace spray::daemon
