#include "spray/daemon/field_cosimulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <fstream>
#include <thread>

#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/daemon/control_loop.hpp"
#include "spray/record/field_sample.hpp"
#include "spray/sim/rig_a_plant.hpp"
#include "spray/sim/rig_b_plant.hpp"

namespace spray::daemon {

namespace {
// The planner and the recorder allocate; on the vehicle they are spray-task, another process.
struct NotTheLoop {
  bool was = alloc::HeapAllocationCounter::this_thread_tracked();
  NotTheLoop() noexcept {
    if (was) alloc::HeapAllocationCounter::untrack_this_thread();
  }
  ~NotTheLoop() {
    if (was) alloc::HeapAllocationCounter::track_this_thread();
  }
};

double fraction_of(const sim::Plant& p, int i) noexcept {
  if (const auto* a = dynamic_cast<const sim::RigAPlant*>(&p)) return a->section_valves().open_fraction(i);
  if (const auto* b = dynamic_cast<const sim::RigBPlant*>(&p)) return b->section_valves().open_fraction(i);
  return ((p.section_feedback() >> i) & 1u) ? 1.0 : 0.0;
}
}  // namespace

sim::Scenario field_scenario(const field::io::Job& job, double accel) {
  if (job.route.empty()) throw std::invalid_argument(job.path + ": [maps] route: --sim --job needs a route");
  field::Route route(job.route);
  double t_end = 0.0;
  sim::Scenario s;
  s.name = "field-job " + job.id;
  s.description = job.field_name;
  s.set_point = sim::SetPointSource::Rate;
  for (const auto& b : route.speed_profile(accel, t_end)) s.speed.push_back({b.t_s, b.speed_mps});
  s.duration_s = t_end + 2.0;
  s.target_rate.push_back({0.0, job.target_rate_lpha});
  return s;
}

FieldCoSimulation::FieldCoSimulation(const sim::SimConfig& config, const can::DbcDatabase& db,
                                     can::VirtualCanBus& hub, const field::io::Job& job, double dt_s)
    : job_(job),
      scenario_(field_scenario(job)),
      hub_(hub),
      world_(config, db, hub.endpoint("rig-sim"), &scenario_, scenario_.duration_s, dt_s),
      route_(job.route),
      boom_(job.boom),
      planner_(job.map, boom_, job.section_control),
      coverage_(0.1),
      rng_(config.seed * 7919u + 17u) {
  std::vector<int> nozzles = job.nozzles_per_section;
  if (nozzles.empty()) nozzles.assign(job.boom.section_widths_m.size(), 1);
  truth_ = std::make_unique<field::FieldTruth>(job.map, boom_, nozzles, job.section_control);
  for (int n : nozzles) total_nozzles_ += n;
  fractions_.assign(job.boom.section_widths_m.size(), 0.0);
  coverage_.reserve_for_area(job.map.area_m2());
  world_.set_hub(&hub);
}

void FieldCoSimulation::fix(double t, ControlLoop& loop) {
  NotTheLoop guard;
  const double sigma = job_.gnss.sim_noise_m;
  field::Fix f;
  f.t_s = t;
  f.antenna = pose_.position + field::Vec2{sigma * normal_(rng_), sigma * normal_(rng_)};
  // Receiver heading (Doppler): 0.2° RTK-class, 0.5° for a DGPS-class receiver (assumption).
  const double heading_sigma = (sigma <= 0.05 ? 0.2 : 0.5) * M_PI / 180.0;
  f.heading_rad = pose_.heading_rad + heading_sigma * normal_(rng_);
  f.speed_mps = world_.vehicle().true_speed_mps() + 0.02 * normal_(rng_);
  // Coverage from what the sections really did: their end-position feedback as it came (every
  // 20 ms, the SectionFeedback period), at the boom pose interpolated between the two fixes.
  // Painting a whole fix interval with the feedback at its end would move every covered edge by
  // up to a fix step (0.28 m at 2.8 m/s).
  if (have_fix_) {
    feedback_.push_back({t, world_.plant().section_feedback()});
    const double span = t - last_fix_.t_s;
    auto at = [&](double tau) {
      const double a = span > 0 ? std::clamp((tau - last_fix_.t_s) / span, 0.0, 1.0) : 1.0;
      return last_fix_.antenna + a * (f.antenna - last_fix_.antenna);
    };
    auto heading = [&](double tau) {
      const double a = span > 0 ? std::clamp((tau - last_fix_.t_s) / span, 0.0, 1.0) : 1.0;
      return last_fix_.heading_rad + a * std::remainder(f.heading_rad - last_fix_.heading_rad, 2.0 * M_PI);
    };
    double t_from = last_fix_.t_s;
    field::SectionMask mask = feedback_mask_at_last_fix_;
    for (const auto& [t_fb, m] : feedback_) {
      if (t_fb > t_from) {
        field::paint_coverage(coverage_, boom_, at(t_from), heading(t_from), at(t_fb), heading(t_fb), mask);
        if (share_out_ != nullptr) field::open_runs(boom_, at(t_from), heading(t_from), at(t_fb), heading(t_fb), mask, painted_);
      }
      t_from = std::max(t_from, t_fb);
      mask = m;
    }
    feedback_mask_at_last_fix_ = world_.plant().section_feedback();
  }
  feedback_.clear();
  if (share_out_ != nullptr) share(t, std::move(painted_));
  if (record_q_ != nullptr) {
    // What was measured, never commanded: the transducer, the measured speed, the feedback.
    const field::Vec2 c = boom_.boom_centre(f.antenna, f.heading_rad);
    record::MeasuredFix m;
    m.t_s = record_t0_s_ + t;
    m.boom_centre = {c.x + job_.map.frame().origin_e, c.y + job_.map.frame().origin_n};
    m.heading_cw_rad = f.heading_rad;
    m.speed_mps = loop.last().speed_mps;
    m.pressure_bar = loop.last().p_raw_bar;
    m.target_rate_lpha = loop.operator_state().target_rate_lpha;
    m.fix_quality = record_fix_quality_;
    m.section_feedback = world_.plant().section_feedback();
    const record::AsAppliedSample r = record::measured_sample(m);
    if (!record_q_->try_enqueue(r)) ++record_dropped_;
  }
  last_fix_ = f;
  have_fix_ = true;
  ++fixes_;
  // What the daemon's Status says it needs ahead of T (spray-task asks that far ahead).
  const LeadProvider& lp = loop.leads();
  const auto all = all_sections_mask(boom_.sections());
  field::Leads leads;
  leads.section_open_s = leads.section_close_s = lp.section_lead_s(all, all) + loop.config_leads().params().dds_latency_s;
  double rate_lead = 0.0;
  for (const auto& za : job_.map.zones())
    for (const auto& zb : job_.map.zones())
      if (za.rate_lpha > 0 && zb.rate_lpha > 0)
        rate_lead = std::max(rate_lead, lp.rate_lead_s(za.rate_lpha, zb.rate_lpha, f.speed_mps, total_nozzles_));
  leads.rate_s = rate_lead;
  const field::PlanOutput out = planner_.plan(f, coverage_, leads, {});
  // Each planned switch as a time-tagged command, through the path DDS commands take.
  auto send_at = [&](OperatorCommand c, double t_s) {
    c.at_ns = t0_ns_ + static_cast<int64_t>(std::llround(t_s * 1e9));
    c.sequence = ++seq_;
    loop.apply(c);
    ++commands_sent_;
  };
  // A mask the planner re-sends for a T already sent replaces it in the loop's queue.
  for (const auto& s : out.sections) {
    OperatorCommand c{};
    c.kind = OperatorCommand::Kind::SectionsAt;
    c.sections_mask = s.mask;
    send_at(c, s.t_s);
  }
  for (const auto& r : out.rates) {
    OperatorCommand c{};
    c.kind = OperatorCommand::Kind::TargetRateAt;
    c.value = r.rate_lpha;
    send_at(c, r.t_s);
  }
}

void FieldCoSimulation::before_cycle(int64_t now_ns, ControlLoop& loop) noexcept {
  hub_.set_time_ns(now_ns);
  world_.step(now_ns);
  if (!started_) {
    started_ = true;
    t0_ns_ = now_ns;
    // The planner starts with every section closed; so does the boom.
    OperatorCommand c{};
    c.kind = OperatorCommand::Kind::Sections;
    c.sections_mask = 0;
    c.sequence = ++seq_;
    loop.apply(c);
  }
  const double t = world_.time_s(now_ns);
  if (script_) script_(t, world_);
  pose_ = route_.at(world_.vehicle().distance_m());
  try {
    if (have_fix_ && t + 1e-9 >= next_feedback_s_) {
      NotTheLoop guard;
      feedback_.push_back({t, world_.plant().section_feedback()});
      next_feedback_s_ = t + 0.02;
    }
    if (t + 1e-9 >= next_fix_s_) {
      fix(t, loop);
      next_fix_s_ += 1.0 / job_.gnss.sim_rate_hz;
    }
    if (t + 1e-9 >= next_truth_s_) {
      NotTheLoop guard;
      const sim::Plant& p = world_.plant();
      for (std::size_t i = 0; i < fractions_.size(); ++i) fractions_[i] = fraction_of(p, static_cast<int>(i));
      field::TruthSample s;
      s.t_s = t;
      s.antenna = pose_.position;
      s.heading_rad = pose_.heading_rad;
      s.speed_mps = world_.vehicle().true_speed_mps();
      s.leg_speed_mps = pose_.leg_speed_mps;
      s.open_fraction = fractions_;
      s.nozzle_flow_lpm = p.nozzle_flow_lpm();
      truth_->step(s);
      next_truth_s_ += 0.005;
      if (keep_track_ && t + 1e-9 >= next_track_s_) {
        track_.push_back({t, pose_.position, pose_.heading_rad});
        next_track_s_ += 0.02;
      }
    }
  } catch (...) {
    // Allocation failure in the planner or the recorder: the run goes on, the figures are short.
  }
  loop.set_truth(world_.plant().true_pressure_bar());
}

void FieldCoSimulation::after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept {
  const OperatorState& op = loop.operator_state();
  world_.record(now_ns, loop.last().p_set_bar, op.spray_on, op.manual ? std::nan("") : op.target_rate_lpha);
  if (record_faults_q_ != nullptr) {
    const uint32_t active = loop.supervisor().decision().active_faults;
    if (active != last_active_faults_) {
      const double t = record_t0_s_ + world_.time_s(now_ns);
      for (uint8_t f = 0; f < kFaultCount; ++f) {
        const uint32_t bit = 1u << f;
        if ((active ^ last_active_faults_) & bit) record_faults_q_->try_enqueue({t, f, (active & bit) != 0});
      }
      last_active_faults_ = active;
    }
  }
}

bool FieldCoSimulation::finished(int64_t) const noexcept {
  return started_ && pose_.finished && world_.vehicle().true_speed_mps() <= 0.0;
}

nlohmann::json FieldCoSimulation::report(const ControlLoop& loop) const {
  const ConfigLeadProvider& model = loop.config_leads();
  const double n = total_nozzles_;
  const field::FieldFigures f = truth_->figures(
      [&](double ra, double rb, double v) { return model.hydraulic_floor_s(ra, rb, v, n); },
      [&](double ra, double rb, double v) { return model.rate_travel_s(ra, rb, v, n); });
  nlohmann::json j;
  j["job"] = job_.id;
  j["field_area_ha"] = f.field_area_m2 / 1e4;
  j["gnss"] = {{"noise_m", job_.gnss.sim_noise_m}, {"rate_hz", job_.gnss.sim_rate_hz}};
  for (const auto& s : f.switch_error) {
    char key[16];
    std::snprintf(key, sizeof key, "%.1f", s.speed_mps);
    j["switch_error_m"][key] = {{"p50", s.abs_m.p50}, {"p95", s.abs_m.p95}, {"max", s.abs_m.max},
                                {"n", s.abs_m.n}, {"mean_signed", s.mean_signed_m},
                                {"unmatched", s.unmatched}};
  }
  j["worst_switches"] = nlohmann::json::array();
  for (const auto& w : f.worst)
    j["worst_switches"].push_back({{"section", w.section + 1}, {"on", w.on}, {"t_s", w.t_s}, {"speed_mps", w.speed_mps},
                                   {"error_m", w.error_m}, {"x", w.where.x}, {"y", w.where.y}});
  j["overlap_pct"] = f.overlap_pct;
  j["skip_pct"] = f.skip_pct;
  j["outside_pct"] = f.outside_pct;
  j["floor"] = {{"overlap_pct", f.floor_overlap_pct}, {"skip_pct", f.floor_skip_pct},
                {"outside_pct", f.floor_outside_pct}};
  j["zones"] = nlohmann::json::array();
  for (const auto& z : f.zones)
    j["zones"].push_back({{"name", z.name}, {"rate_lpha", z.rate_lpha}, {"rate_error_pct", z.rate_error_pct},
                          {"area_m2", z.area_m2}, {"transition_m", z.transition_m},
                          {"transition_floor_m", z.transition_floor_m}, {"worst_ratio", z.worst_ratio},
                          {"transitions", z.transitions},
                          // one boom pressure: its own floors; crossings the whole boom makes at once
                          {"single_pressure_floor_m", z.single_pressure_floor_m},
                          {"rate_error_floor_pct", z.rate_error_floor_pct},
                          {"square_transitions", z.square_transitions},
                          {"square_transition_m", z.square_transition_m},
                          {"square_floor_m", z.square_floor_m},
                          {"step_only_transitions", z.step_only_transitions},
                          {"step_only_transition_m", z.step_only_transition_m},
                          {"step_only_floor_m", z.step_only_floor_m},
                          // the one boom pressure through the valve: the floor the target is judged against
                          {"combined_floor_m", z.combined_floor_m}});
  j["zone_crossings"] = nlohmann::json::array();
  for (const auto& c : f.crossings)
    j["zone_crossings"].push_back({{"section", c.section + 1}, {"from", job_.map.zones()[static_cast<std::size_t>(c.zone_from)].name},
                                   {"to", job_.map.zones()[static_cast<std::size_t>(c.zone_to)].name},
                                   {"speed_mps", c.speed_mps}, {"length_m", c.length_m},
                                   {"hydraulic_floor_m", c.hydraulic_floor_m},
                                   {"single_pressure_floor_m", c.single_pressure_floor_m},
                                   {"start_m", c.start_m}, {"section_change", c.section_change},
                                   {"x", c.where.x}, {"y", c.where.y}, {"t_s", c.t_s},
                                   {"combined_floor_m", c.combined_floor_m}});
  j["volume_l"] = f.volume_l;
  j["prescribed_volume_l"] = f.prescribed_volume_l;
  {  // as-applied record: the true sprayed area (each cell once, inside and outside the field)
    std::size_t cells = 0;
    truth_->coverage().for_each_painted([&](field::Vec2, int) { ++cells; });
    const double c = truth_->coverage().cell_m();
    j["sprayed_area_m2"] = static_cast<double>(cells) * c * c;
  }
  const auto all = all_sections_mask(boom_.sections());
  j["leads"] = {{"section_s", loop.leads().section_lead_s(all, all)},
                {"lead_source", "config estimate: compensation max_lead_s + section_switch_s/2"}};
  j["commands"] = commands_sent_;
  j["fixes"] = fixes_;
  j["timed_late"] = loop.timed_late();
  return j;
}

void FieldCoSimulation::set_record_queue(RecordQueue* q, double t0_unix_s, int fix_quality) noexcept {
  record_q_ = q;
  record_t0_s_ = t0_unix_s;
  record_fix_quality_ = fix_quality;
}

record::BoomGeometry FieldCoSimulation::record_boom(const control::NozzleModel& nozzle) const {
  std::vector<double> edges;
  for (int k = 0; k <= boom_.sections(); ++k) edges.push_back(boom_.edge_offset_m(k));
  return record::boom_from_edges(edges, job_.boom.antenna_lateral_m, job_.nozzles_per_section, nozzle);
}

std::size_t FieldCoSimulation::paint_resumed(const std::vector<record::Polygon>& projected) {
  // Each row's span is painted as one cell-high quad, so every cell centre inside the recorded
  // area counts once.
  const double cell = coverage_.cell_m();
  std::size_t painted = 0;
  for (const auto& r : record::cell_rows(projected, {job_.map.frame().origin_e, job_.map.frame().origin_n}, cell))
    painted += coverage_.paint_quad({r.x0, r.y - cell / 2}, {r.x0, r.y + cell / 2}, {r.x1, r.y - cell / 2},
                                    {r.x1, r.y + cell / 2});
  return painted;
}

void FieldCoSimulation::set_coverage_share(SegmentQueue* out, SegmentQueue* in, const std::string& rig_id,
                                           int lockstep_peers, double wait_timeout_s) {
  share_out_ = out;
  share_in_ = in;
  rig_id_ = rig_id;
  lockstep_peers_ = lockstep_peers;
  wait_timeout_s_ = wait_timeout_s;
  // A peer's coverage reaches this planner one fix period late: it paints at its fix, this
  // planner reads it at its next (DDS itself takes milliseconds).
  peers_ = std::make_unique<field::PeerCoverage>(rig_id, job_.id, 1.0 / job_.gnss.sim_rate_hz);
}

void FieldCoSimulation::share(double t, std::vector<field::SwathQuad>&& quads) {
  // Published before waiting: two rigs at the same fix then always see each other's.
  field::CoverageSegment out{rig_id_, job_.id, t, false, std::move(quads)};
  painted_.clear();
  if (share_out_->enqueue(std::move(out))) ++segments_out_;
  auto drain = [&] {
    bool any = false;
    field::CoverageSegment s;
    while (share_in_->try_dequeue(s)) {
      peers_->accept(std::move(s));
      ++segments_in_;
      any = true;
    }
    return any;
  };
  drain();
  if (lockstep_peers_ > 0) {
    const double need = t - peers_->delay_s();
    auto behind = [&] {
      return peers_->peers() < static_cast<std::size_t>(lockstep_peers_) || peers_->slowest_peer_s() < need - 1e-9;
    };
    auto last_progress = std::chrono::steady_clock::now();
    const auto t0 = last_progress;
    while (behind()) {
      if (drain()) {
        last_progress = std::chrono::steady_clock::now();
        continue;
      }
      if (std::chrono::steady_clock::now() - last_progress > std::chrono::duration<double>(wait_timeout_s_)) {
        // The peer is gone or never came: run on alone rather than hang.
        ++lockstep_timeouts_;
        lockstep_peers_ = 0;
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    waited_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  peers_->paint_until(t, coverage_);
}

nlohmann::json FieldCoSimulation::share_report() const {
  if (peers_ == nullptr) return nullptr;
  return {{"rig_id", rig_id_},
          {"peers", peers_->peers()},
          {"delay_s", peers_->delay_s()},
          {"segments_out", segments_out_},
          {"segments_in", segments_in_},
          {"peer_quads_painted", peers_->quads_painted()},
          {"echoes_dropped", peers_->echoes_dropped()},
          {"lockstep_wait_s", waited_s_},
          {"lockstep_timeouts", lockstep_timeouts_}};
}

void FieldCoSimulation::write_truth_json(const std::string& path) const {
  nlohmann::json j;
  j["job"] = job_.id;
  j["cell_m"] = truth_->coverage().cell_m();
  nlohmann::json tr = nlohmann::json::array();
  for (const auto& s : track_) tr.push_back({s.t_s, s.antenna.x, s.antenna.y, s.heading_rad});
  j["track"] = std::move(tr);
  // The true coverage (valves past half open), as runs of cells along each row: [row, col0, col1).
  std::vector<std::pair<int, int>> cells;
  const double c = truth_->coverage().cell_m();
  truth_->coverage().for_each_painted([&](field::Vec2 p, int) {
    cells.emplace_back(static_cast<int>(std::floor(p.y / c)), static_cast<int>(std::floor(p.x / c)));
  });
  std::sort(cells.begin(), cells.end());
  nlohmann::json runs = nlohmann::json::array();
  for (std::size_t k = 0; k < cells.size();) {
    std::size_t e = k + 1;
    while (e < cells.size() && cells[e].first == cells[k].first && cells[e].second == cells[e - 1].second + 1) ++e;
    runs.push_back({cells[k].first, cells[k].second, cells[e - 1].second + 1});
    k = e;
  }
  j["coverage_runs"] = std::move(runs);
  std::ofstream(path) << j.dump();
}

void FieldCoSimulation::write_map_json(const std::string& path) const {
  nlohmann::json j;
  auto ring = [](const field::Ring& r) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& p : r) a.push_back({p.x, p.y});
    return a;
  };
  for (const auto& p : job_.map.boundary()) {
    j["boundary"].push_back(ring(p.outer));
    for (const auto& h : p.holes) j["holes"].push_back(ring(h));
  }
  for (const auto& z : job_.map.zones()) j["zones"].push_back({{"name", z.name}, {"rate_lpha", z.rate_lpha}, {"ring", ring(z.shape.outer)}});
  // As-applied rate under each section, every 0.5 m.
  nlohmann::json s = nlohmann::json::array();
  for (const auto& log : truth_->rate_samples()) {
    double last = -1e9;
    for (const auto& r : log) {
      if (r.s_m - last < 0.5 || r.fraction < 0.05f) continue;
      last = r.s_m;
      s.push_back({std::round(r.p.x * 100) / 100, std::round(r.p.y * 100) / 100, std::round(r.rate_lpha * 10) / 10});
    }
  }
  j["applied"] = s;
  // Overlap, skip and outside on a 0.5 m grid (sampled from the true coverage at 10 cm).
  nlohmann::json over = nlohmann::json::array(), skip = nlohmann::json::array(), out = nlohmann::json::array();
  const field::Box b = job_.map.box();
  const auto& cov = truth_->coverage();
  for (double y = b.min_y - 20; y < b.max_y + 20; y += 0.5)
    for (double x = b.min_x - 20; x < b.max_x + 20; x += 0.5) {
      const field::Vec2 p{x, y};
      const int c = cov.count_at(p);
      const bool ok = job_.map.sprayable(p);
      if (ok && c >= 2) over.push_back({x, y});
      else if (ok && c == 0) skip.push_back({x, y});
      else if (!ok && c > 0) out.push_back({x, y});
    }
  j["overlap"] = over;
  j["skip"] = skip;
  j["outside"] = out;
  j["route"] = nlohmann::json::array();
  for (const auto& leg : job_.route) j["route"].push_back(ring(leg.points));
  std::ofstream(path) << j.dump();
}

}  // namespace spray::daemon
