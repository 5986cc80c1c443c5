#include "spray/task/task_core.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <utility>

namespace spray::task {

TaskCore::TaskCore(const field::FieldMap& map, const field::BoomFootprint& boom,
                   const field::SectionControlParams& params, const TaskConfig& config)
    : map_(map), boom_(boom), params_(params), config_(config), monitor_(config.gnss),
      coverage_(config.coverage_cell_m) {
  planner_.emplace(map, boom, params);
  snap_.hold_left_m = monitor_.hold_left_m();
  // The sprayable area: the boundary less 0-rate zones, sampled on the coverage grid once.
  const auto box = map.box();
  const double c = config_.coverage_cell_m * 5.0;  // 50 cm: the total, not the coverage, is sampled
  double sprayable = 0.0;
  for (double y = box.min_y + c / 2; y < box.max_y; y += c)
    for (double x = box.min_x + c / 2; x < box.max_x; x += c)
      if (map.sprayable({x, y})) sprayable += c * c;
  snap_.area_total_m2 = sprayable;
}

int64_t realtime_ns(double t_s) noexcept {
  if (!std::isfinite(t_s) || t_s <= 0.0 || t_s >= 9.2e9) return 0;
  // Whole seconds and the fraction apart: t_s × 1e9 in one product would round to 256 ns.
  const double whole = std::floor(t_s);
  return static_cast<int64_t>(whole) * 1'000'000'000 + std::llround((t_s - whole) * 1e9);
}

field::Leads TaskCore::plan_leads() const {
  field::Leads l = config_.leads;
  const double a = allowance();
  for (double& v : l.open_s) v += a;
  for (double& v : l.close_s) v += a;
  l.section_open_s += a;
  l.section_close_s += a;
  l.rate_s += a;
  return l;
}

uint64_t TaskCore::all_mask() const {
  const int n = boom_.sections();
  return n >= 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1;
}

void TaskCore::set_leads(double open_s, double close_s, double rate_s) {
  if (open_s >= 0.0) config_.leads.section_open_s = open_s;
  if (close_s >= 0.0) config_.leads.section_close_s = close_s;
  if (rate_s >= 0.0) config_.leads.rate_s = rate_s;
}

void TaskCore::on_operator_sections(uint64_t mask) {
  // Off by hand stays off; on by hand gives the section back to the planner.
  op_.enabled = mask & all_mask();
  snap_.operator_off = ~mask & all_mask();
}

void TaskCore::on_operator_master(bool on) {
  op_.master_on = on;
  snap_.master_on = on;
}

void TaskCore::on_telemetry(double t_s, double speed_mps, uint64_t fb_mask, double applied_rate_lpha) {
  if (last_telemetry_t_ >= 0.0 && t_s > last_telemetry_t_) {
    const double dt = std::min(t_s - last_telemetry_t_, 1.0);  // a gap is not travel
    snap_.odometer_m += speed_mps * dt;
    double open_w = 0.0;
    for (int i = 0; i < boom_.sections(); ++i)
      if ((snap_.fb_mask >> i) & 1u) open_w += boom_.section_width_m(i);
    if (std::isfinite(applied_rate_lpha) && applied_rate_lpha > 0.0)
      snap_.volume_l += applied_rate_lpha * speed_mps * open_w / 1e4 * dt;  // L/ha · ha/s · s
  }
  last_telemetry_t_ = t_s;
  snap_.fb_mask = fb_mask;
  if (!std::isfinite(snap_.speed_mps) || snap_.speed_mps == 0.0) snap_.speed_mps = speed_mps;
}

void TaskCore::on_fix(double t_s, const gnss::GnssFix& fix, field::Vec2 pos, double heading_rad) {
  monitor_.on_fix(t_s, snap_.odometer_m, fix);
  snap_.quality = fix.quality;
  if (fix.has_position()) {
    snap_.lat_deg = fix.lat_deg;
    snap_.lon_deg = fix.lon_deg;
    snap_.eph_m = fix.eph_m;
    if (std::isfinite(fix.track_deg)) snap_.track_deg = fix.track_deg;
    if (std::isfinite(fix.speed_mps)) snap_.speed_mps = fix.speed_mps;
    snap_.antenna = pos;
    snap_.heading_rad = heading_rad;
    snap_.have_position = true;
  }
  sync_gnss();
  if (!monitor_.position_usable()) {
    last_pos_.reset();  // no coverage is painted across a fault
    return;
  }
  if (closed_sent_) planner_.emplace(map_, boom_, params_);  // resume from "all off"
  if (last_pos_) {
    field::paint_coverage(coverage_, boom_, *last_pos_, last_heading_, pos, heading_rad, snap_.fb_mask);
    field::open_runs(boom_, *last_pos_, last_heading_, pos, heading_rad, snap_.fb_mask, painted_);
  }
  last_pos_ = pos;
  last_heading_ = heading_rad;
  closed_sent_ = false;
  const field::Fix f{t_s - config_.gnss_latency_s, pos, heading_rad, snap_.speed_mps};
  enqueue(planner_->plan(f, coverage_, plan_leads(), op_));
}

void TaskCore::enqueue(const field::PlanOutput& plan) {
  uint64_t prev = pending_.empty() ? snap_.cmd_mask : pending_.back().mask;
  for (const auto& s : plan.sections) {
    // The mask before T: a re-sent command (field::PlanOutput) may fall before pending ones.
    double before_t = -1e300;
    prev = snap_.cmd_mask;
    for (const TaskCommand& c : pending_)
      if (c.kind == TaskCommand::Kind::Sections && c.at_t_s < s.t_s - 1e-3 && c.at_t_s > before_t)
        before_t = c.at_t_s, prev = c.mask;
    const uint64_t opens = s.mask & ~prev, closes = prev & ~s.mask;
    double lead = 0.0;
    for (int i = 0; i < boom_.sections(); ++i) {
      if ((opens >> i) & 1u) lead = std::max(lead, config_.leads.open(i));
      if ((closes >> i) & 1u) lead = std::max(lead, config_.leads.close(i));
    }
    if (op_.mode == field::SectionMode::Auto) {
      // A later wish for the same T replaces the earlier one.
      pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                    [&](const TaskCommand& c) {
                                      return c.kind == TaskCommand::Kind::Sections && std::fabs(c.at_t_s - s.t_s) < 1e-3;
                                    }),
                     pending_.end());
      pending_.push_back({TaskCommand::Kind::Sections, release_time_s(s.t_s, lead, allowance()), s.t_s, s.mask, 0.0,
                          config_.timed});
    }
    prev = s.mask;
  }
  for (const auto& r : plan.rates)
    if (op_.mode == field::SectionMode::Auto)
      pending_.push_back({TaskCommand::Kind::TargetRate, release_time_s(r.t_s, config_.leads.rate_s, allowance()),
                          r.t_s, prev, r.rate_lpha, config_.timed});
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const TaskCommand& a, const TaskCommand& b) { return a.send_t_s < b.send_t_s; });
}

void TaskCore::close_all(double t_s) {
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                [](const TaskCommand& c) { return c.kind == TaskCommand::Kind::Sections; }),
                 pending_.end());
  // Timed: "all off at now + the close's send lead", the moment the hold distance is used up.
  const double at = config_.timed ? t_s + config_.leads.section_close_s + allowance() : t_s;
  pending_.push_front({TaskCommand::Kind::Sections, t_s, at, 0, 0.0, config_.timed});
  closed_sent_ = true;
}

void TaskCore::recount_area() {
  double done = 0.0;
  const double cell2 = coverage_.cell_m() * coverage_.cell_m();
  coverage_.for_each_painted([&](field::Vec2 p, int count) {
    if (count > 0 && map_.sprayable(p)) done += cell2;
  });
  snap_.area_done_m2 = done;
}

void TaskCore::sync_gnss() {
  snap_.gnss_state = monitor_.state();
  snap_.gnss_reason = monitor_.reason();
  snap_.gnss_faults = monitor_.faults();
  snap_.hold_left_m = monitor_.hold_left_m();
}

std::vector<TaskCommand> TaskCore::due(double t_s) {
  monitor_.tick(t_s, snap_.odometer_m);
  sync_gnss();
  snap_.mode = op_.mode;
  if (monitor_.state() == gnss::GnssState::kHolding) {
    // Holding: the sections keep their state; planned switches past the fix are not trusted.
    pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                  [](const TaskCommand& c) { return c.kind == TaskCommand::Kind::Sections; }),
                   pending_.end());
  }
  // Close early enough that the valves are shut when the hold distance is used up: the close
  // lead at the present speed before it (docs/field-job-live.md, the fix-loss rule). Timed, the
  // close lands at now + lead + allowance; it is sent one more allowance early, so that a late
  // loop or Telemetry still has the valves shut within the hold.
  const bool hold_used = monitor_.state() == gnss::GnssState::kClosed ||
                         (monitor_.state() == gnss::GnssState::kHolding &&
                          monitor_.hold_left_m() <= snap_.speed_mps * (config_.leads.section_close_s + 2 * allowance()));
  if (hold_used && !closed_sent_ && snap_.cmd_mask != 0) close_all(t_s);
  // Plain commands: everything due now collapses to one sections command and one rate command
  // (the newest): two masks in the same instant would only make the valves flap. Time-tagged
  // ones each keep their T (the daemon queues them in the order of T).
  std::vector<TaskCommand> out;
  auto emit_sections = [&](TaskCommand c) {
    // The operator wins at send time too: a section switched off by hand meanwhile stays off.
    if (op_.mode == field::SectionMode::Auto) c.mask &= op_.master_on ? op_.enabled : 0;
    if (c.mask == snap_.cmd_mask) return;
    snap_.cmd_mask = c.mask;
    out.push_back(c);
  };
  auto emit_rate = [&](const TaskCommand& c) {
    if (c.rate_lpha == snap_.target_rate_lpha) return;
    snap_.target_rate_lpha = c.rate_lpha;
    out.push_back(c);
  };
  std::optional<TaskCommand> sections, rate;
  while (!pending_.empty() && pending_.front().send_t_s <= t_s) {
    const TaskCommand c = pending_.front();
    pending_.pop_front();
    const bool s = c.kind == TaskCommand::Kind::Sections;
    if (c.timed)
      s ? emit_sections(c) : emit_rate(c);
    else
      (s ? sections : rate) = c;
  }
  if (sections) emit_sections(*sections);
  if (rate) emit_rate(*rate);
  snap_.commands_sent += static_cast<uint32_t>(out.size());
  for (const auto& c : out) snap_.commands_timed += c.timed ? 1u : 0u;
  if (t_s - last_area_t_ >= config_.area_every_s) {
    recount_area();
    last_area_t_ = t_s;
  }
  return out;
}

void TaskCore::paint_peer(const std::vector<field::SwathQuad>& quads) {
  for (const auto& q : quads) coverage_.paint_quad(q.l0, q.r0, q.l1, q.r1);
}

std::vector<field::SwathQuad> TaskCore::take_painted() { return std::exchange(painted_, {}); }

}  // namespace spray::task
