#include "spray/field/field_truth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>

namespace spray::field {

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = static_cast<int>(v.size());
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto q = [&](double f) {
    const double idx = f * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(idx));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  p.p50 = q(0.5);
  p.p95 = q(0.95);
  p.max = v.back();
  return p;
}

FieldTruth::FieldTruth(const FieldMap& map, const BoomFootprint& boom, std::vector<int> nozzles,
                       const SectionControlParams& rule, double cell_m)
    : map_(map), boom_(boom), nozzles_(std::move(nozzles)), rule_(map, boom, rule), actual_(cell_m), floor_(cell_m) {
  const auto n = static_cast<std::size_t>(boom.sections());
  if (nozzles_.size() != n) throw std::invalid_argument("FieldTruth: one nozzle count per section");
  prev_fraction_.assign(n, 0.0);
  ideal_prev_.assign(n, false);
  floor_state_.assign(n, false);
  ideal_events_.resize(n);
  floor_pending_.resize(n);
  valve_events_.resize(n);
  samples_.resize(n);
  s_centre_.assign(n, 0.0);
  prev_centre_.assign(n, Vec2{});
}

void FieldTruth::step(const TruthSample& s) {
  const int n = boom_.sections();
  std::array<Vec2, kMaxSections + 1> e{};
  boom_.edges(s.antenna, s.heading_rad, e);
  // The rule (boundary, zones, coverage) is read one cell ahead of the line (nearer, the cell may
  // be one this very stroke has just painted); its answer belongs to the moment the line gets
  // there, a / v later.
  const double a = actual_.cell_m();
  const Vec2 ahead = a * heading_vector(s.heading_rad);
  const double t_ahead = s.speed_mps > 0.05 ? a / s.speed_mps : 0.0;
  if (first_) {
    prev_edges_.assign(e.begin(), e.begin() + n + 1);
    for (int i = 0; i < n; ++i) prev_centre_[static_cast<std::size_t>(i)] = 0.5 * (e[i] + e[i + 1]);
  }
  const double dt = first_ ? 0.0 : s.t_s - prev_.t_s;
  const auto boom_rate = static_cast<float>(rule_.rate_for(s.antenna, s.heading_rad));
  int open_sections = 0;
  for (int i = 0; i < n; ++i) open_sections += s.open_fraction[static_cast<std::size_t>(i)] >= 0.5;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double f = std::clamp(s.open_fraction[k], 0.0, 1.0);
    // Valve passes 50 %: interpolated (the fraction ramps linearly between samples).
    if (!first_ && (prev_fraction_[k] < 0.5) != (f < 0.5)) {
      const double w = (0.5 - prev_fraction_[k]) / (f - prev_fraction_[k]);
      valve_events_[k].push_back({prev_.t_s + w * dt, f >= 0.5, s.leg_speed_mps});
    }
    // Where the rule says this section should switch, on the ground really sprayed so far.
    const bool ideal = rule_.wants_on(i, e[k] + ahead, e[k + 1] + ahead, actual_);
    if (!first_ && ideal != ideal_prev_[k])
      ideal_events_[k].push_back({prev_.t_s + 0.5 * dt + t_ahead, ideal, s.leg_speed_mps, 0.5 * (e[k] + e[k + 1])});
    ideal_prev_[k] = ideal;
    // The floor: instant valves at the exact position, on their own coverage.
    const bool fl = rule_.wants_on(i, e[k] + ahead, e[k + 1] + ahead, floor_);
    if (!first_) {
      if (f >= 0.5) actual_.paint_quad(prev_edges_[k], prev_edges_[k + 1], e[k], e[k + 1]);
      if (floor_state_[k]) floor_.paint_quad(prev_edges_[k], prev_edges_[k + 1], e[k], e[k + 1]);
    }
    // The floor's valve takes the state read a ahead once the line has got there.
    auto& pend = floor_pending_[k];
    if (pend.empty() ? fl != floor_state_[k] : fl != pend.back().on) pend.push_back({s.t_s + t_ahead, fl, 0.0});
    while (!pend.empty() && pend.front().t <= s.t_s) {
      floor_state_[k] = pend.front().on;
      pend.erase(pend.begin());
    }
    // Volume and as-applied rate under the section (000 eq. 1 over the section's width).
    const double q = s.nozzle_flow_lpm * f * nozzles_[k];  // L/min
    volume_l_ += q * dt / 60.0;
    const Vec2 c = 0.5 * (e[k] + e[k + 1]);
    s_centre_[k] += norm(c - prev_centre_[k]);
    prev_centre_[k] = c;
    auto& log = samples_[k];
    if (log.empty() || s_centre_[k] - log.back().s_m >= 0.05) {
      const double rate = s.speed_mps > 0.1 ? q * 1e4 / (s.speed_mps * boom_.section_width_m(i) * 60.0) : 0.0;
      log.push_back({c, static_cast<float>(rate), static_cast<float>(f), map_.zone_at(c), s_centre_[k],
                     map_.sprayable(c), static_cast<float>(s.speed_mps), boom_rate, open_sections, s.t_s});
    }
    prev_fraction_[k] = f;
  }
  prev_edges_.assign(e.begin(), e.begin() + n + 1);
  prev_ = s;
  first_ = false;
}

double FieldTruth::one_pressure_through_valve(const std::vector<RateSample>& log, std::size_t lo, std::size_t hi,
                                              double rate_ref, const HydraulicFloor& travel, double v) const {
  // Valve position as seconds of full-drive travel from the pressure of rate_ref (monotone in the
  // rate); the valve moves at most 1 s of it per second. The one-pressure ask is led by L and
  // followed at that speed; the best L for this section gives its floor. Samples are 5 cm apart.
  if (!(v > 0.1)) return 0.0;
  auto u = [&](double r) { const double t = travel(rate_ref, r, v); return r >= rate_ref ? t : -t; };
  const auto& zones = map_.zones();
  const std::size_t n = hi - lo + 1;
  std::vector<double> ask(n), band_lo(n), band_hi(n);
  double prev = rate_ref;
  for (std::size_t m = 0; m < n; ++m) {
    const double r = log[lo + m].boom_rate_lpha > 0.0f ? log[lo + m].boom_rate_lpha : prev;
    prev = r;
    ask[m] = u(r);
    const double zr = zones[static_cast<std::size_t>(log[lo + m].zone)].rate_lpha;
    band_lo[m] = u(0.95 * zr);
    band_hi[m] = u(1.05 * zr);
  }
  double span = 0.0;
  for (std::size_t m = 0; m < n; ++m) span = std::max(span, std::abs(ask[m] - ask[0]));
  double best = INFINITY;
  for (double lead_s = 0.0; lead_s <= span + 1e-9; lead_s += 0.01) {
    double x = ask[0], first = NAN, last = NAN;
    for (std::size_t m = 0; m < n; ++m) {
      const std::size_t ahead = std::min(n - 1, m + static_cast<std::size_t>(std::lround(lead_s * v / 0.05)));
      const double step = m > 0 ? (log[lo + m].s_m - log[lo + m - 1].s_m) / v : 0.0;
      x += std::clamp(ask[ahead] - x, -step, step);
      if (x < band_lo[m] - 1e-12 || x > band_hi[m] + 1e-12) {
        if (std::isnan(first)) first = log[lo + m].s_m;
        last = log[lo + m].s_m;
      }
    }
    best = std::min(best, std::isnan(first) ? 0.0 : last - first + 0.05);
  }
  return std::isfinite(best) ? best : 0.0;
}

FieldFigures FieldTruth::figures(const HydraulicFloor& hydraulic_floor, const HydraulicFloor& valve_travel) const {
  FieldFigures out;
  out.field_area_m2 = map_.area_m2();
  out.volume_l = volume_l_;
  // Switch error: each ideal switch against the nearest valve crossing of the same direction.
  std::map<int, std::vector<double>> abs_by_speed, signed_by_speed;
  std::map<int, int> unmatched;
  for (std::size_t k = 0; k < ideal_events_.size(); ++k) {
    for (const Event& ie : ideal_events_[k]) {
      const int key = static_cast<int>(std::lround(ie.speed * 10));
      const Event* best = nullptr;
      for (const Event& ve : valve_events_[k])
        if (ve.on == ie.on && std::abs(ve.t - ie.t) < 2.0 && (!best || std::abs(ve.t - ie.t) < std::abs(best->t - ie.t)))
          best = &ve;
      if (!best) {
        ++unmatched[key];
        abs_by_speed[key];
        continue;
      }
      const double err = (best->t - ie.t) * ie.speed;
      out.worst.push_back({static_cast<int>(k), ie.on, ie.t, ie.speed, err, ie.where});
      abs_by_speed[key].push_back(std::abs(err));
      signed_by_speed[key].push_back(err);
    }
  }
  std::sort(out.worst.begin(), out.worst.end(),
            [](const SwitchEvent& a, const SwitchEvent& b) { return std::abs(a.error_m) > std::abs(b.error_m); });
  if (out.worst.size() > 400) out.worst.resize(400);
  for (auto& [key, v] : abs_by_speed) {
    SwitchErrorAtSpeed s;
    s.speed_mps = key / 10.0;
    s.abs_m = percentiles(v);
    double sum = 0;
    for (double x : signed_by_speed[key]) sum += x;
    s.mean_signed_m = signed_by_speed[key].empty() ? 0.0 : sum / static_cast<double>(signed_by_speed[key].size());
    s.unmatched = unmatched[key];
    out.switch_error.push_back(s);
  }

  // Overlap, skip (inside the sprayable area), outside (sprayed where not sprayable).
  const double cell = actual_.cell_m(), cell_a = cell * cell;
  const Box b = map_.box();
  double skip = 0, over = 0, fskip = 0, fover = 0, prescribed = 0;
  for (double y = std::floor(b.min_y / cell) * cell + cell / 2; y < b.max_y; y += cell)
    for (double x = std::floor(b.min_x / cell) * cell + cell / 2; x < b.max_x; x += cell) {
      const double r = map_.rate_at({x, y});
      if (r <= 0.0) continue;
      const int c = actual_.count_at({x, y}), fc = floor_.count_at({x, y});
      skip += c == 0;
      over += c >= 2;
      fskip += fc == 0;
      fover += fc >= 2;
      if (c > 0) prescribed += r * cell_a / 1e4;
    }
  double outside = 0, foutside = 0;
  actual_.for_each_painted([&](Vec2 p, int) { outside += !map_.sprayable(p); });
  floor_.for_each_painted([&](Vec2 p, int) { foutside += !map_.sprayable(p); });
  const double pct = 100.0 * cell_a / out.field_area_m2;
  out.skip_pct = skip * pct;
  out.overlap_pct = over * pct;
  out.outside_pct = outside * pct;
  out.floor_skip_pct = fskip * pct;
  out.floor_overlap_pct = fover * pct;
  out.floor_outside_pct = foutside * pct;
  out.prescribed_volume_l = prescribed;

  // Zones: transitions where a section centre crosses from one rated zone into another.
  const auto& zones = map_.zones();
  std::vector<ZoneFigures> zf(zones.size());
  std::vector<double> err_w(zones.size(), 0.0), w_sum(zones.size(), 0.0), floor_sum(zones.size(), 0.0), tr_sum(zones.size(), 0.0);
  std::vector<double> sp_sum(zones.size(), 0.0), sp_err_w(zones.size(), 0.0), sq_len(zones.size(), 0.0), sq_floor(zones.size(), 0.0);
  std::vector<double> so_len(zones.size(), 0.0), so_floor(zones.size(), 0.0), comb_sum(zones.size(), 0.0);
  for (std::size_t z = 0; z < zones.size(); ++z) {
    zf[z].name = zones[z].name;
    zf[z].rate_lpha = zones[z].rate_lpha;
  }
  constexpr double kWindow = 10.0;  // m either side of the crossing
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const auto& log = samples_[k];
    std::vector<bool> excluded(log.size(), false);
    for (std::size_t j = 1; j < log.size(); ++j) {
      const int za = log[j - 1].zone, zb = log[j].zone;
      if (za < 0 || zb < 0 || za == zb) continue;
      const double ra = zones[static_cast<std::size_t>(za)].rate_lpha, rb = zones[static_cast<std::size_t>(zb)].rate_lpha;
      if (ra <= 0 || rb <= 0 || ra == rb) continue;
      const double s0 = log[j].s_m;
      std::size_t lo = j, hi = j;
      while (lo > 0 && s0 - log[lo - 1].s_m <= kWindow) --lo;
      while (hi + 1 < log.size() && log[hi + 1].s_m - s0 <= kWindow) ++hi;
      bool clean = true;
      for (std::size_t m = lo; m <= hi && clean; ++m)
        clean = log[m].fraction >= 0.999f && (log[m].zone == za || log[m].zone == zb) && log[m].sprayable;
      if (!clean || s0 - log[lo].s_m < kWindow * 0.8 || log[hi].s_m - s0 < kWindow * 0.8) continue;
      double first = NAN, last = NAN;
      for (std::size_t m = lo; m <= hi; ++m) {
        const double zr = zones[static_cast<std::size_t>(log[m].zone)].rate_lpha;
        if (std::abs(log[m].rate_lpha - zr) > 0.05 * zr) {
          if (std::isnan(first)) first = log[m].s_m;
          last = log[m].s_m;
        }
      }
      const double len = std::isnan(first) ? 0.0 : last - first + 0.05;
      double sp_first = NAN, sp_last = NAN;  // the same for the boom's best single rate
      for (std::size_t m = lo; m <= hi; ++m) {
        const double zr = zones[static_cast<std::size_t>(log[m].zone)].rate_lpha;
        if (std::abs(log[m].boom_rate_lpha - zr) > 0.05 * zr) {
          if (std::isnan(sp_first)) sp_first = log[m].s_m;
          sp_last = log[m].s_m;
        }
      }
      const double sp_len = std::isnan(sp_first) ? 0.0 : sp_last - sp_first + 0.05;
      if (!std::isnan(first))
        for (std::size_t m = lo; m <= hi; ++m)
          if (log[m].s_m >= first && log[m].s_m <= last) excluded[m] = true;
      auto& z = zf[static_cast<std::size_t>(zb)];
      const double fl = hydraulic_floor ? hydraulic_floor(ra, rb, log[j].speed_mps) * log[j].speed_mps : 0.0;
      const double comb = std::max(fl, valve_travel && valve_travel(ra, rb, log[j].speed_mps) > 0.0 ? one_pressure_through_valve(log, lo, hi, ra, valve_travel, log[j].speed_mps) : sp_len);
      z.transitions++;
      tr_sum[static_cast<std::size_t>(zb)] += len;
      floor_sum[static_cast<std::size_t>(zb)] += fl;
      sp_sum[static_cast<std::size_t>(zb)] += sp_len;
      comb_sum[static_cast<std::size_t>(zb)] += comb;
      bool section_change = false;
      for (std::size_t m = lo + 1; m <= hi; ++m) section_change |= log[m].open_sections != log[m - 1].open_sections;
      if (sp_len <= 0.1) {
        z.square_transitions++;
        sq_len[static_cast<std::size_t>(zb)] += len;
        sq_floor[static_cast<std::size_t>(zb)] += fl;
        if (!section_change) {
          z.step_only_transitions++;
          so_len[static_cast<std::size_t>(zb)] += len;
          so_floor[static_cast<std::size_t>(zb)] += fl;
        }
      }
      out.crossings.push_back({static_cast<int>(k), za, zb, log[j].speed_mps, len, fl, sp_len,
                               std::isnan(first) ? 0.0 : first - s0, log[j].p, section_change, log[j].t_s, comb});
      if (fl > 0) z.worst_ratio = std::max(z.worst_ratio, len / fl);
    }
    for (std::size_t m = 0; m < log.size(); ++m) {
      const int zi = log[m].zone;
      if (zi < 0 || excluded[m] || log[m].fraction < 0.999f || !log[m].sprayable) continue;
      if (actual_.count_at(log[m].p) >= 2) continue;  // overlap is its own figure
      const double zr = zones[static_cast<std::size_t>(zi)].rate_lpha;
      if (zr <= 0) continue;
      const double w = boom_.section_width_m(static_cast<int>(k)) * 0.05;
      err_w[static_cast<std::size_t>(zi)] += w * (log[m].rate_lpha - zr) / zr;
      w_sum[static_cast<std::size_t>(zi)] += w;
      sp_err_w[static_cast<std::size_t>(zi)] += w * (log[m].boom_rate_lpha - zr) / zr;
    }
  }
  for (std::size_t z = 0; z < zones.size(); ++z) {
    if (zones[z].rate_lpha <= 0) continue;
    zf[z].area_m2 = w_sum[z];
    zf[z].rate_error_pct = w_sum[z] > 0 ? 100.0 * err_w[z] / w_sum[z] : 0.0;
    if (zf[z].transitions > 0) {
      zf[z].transition_m = tr_sum[z] / zf[z].transitions;
      zf[z].transition_floor_m = floor_sum[z] / zf[z].transitions;
      zf[z].single_pressure_floor_m = sp_sum[z] / zf[z].transitions;
      zf[z].combined_floor_m = comb_sum[z] / zf[z].transitions;
    }
    zf[z].rate_error_floor_pct = w_sum[z] > 0 ? 100.0 * sp_err_w[z] / w_sum[z] : 0.0;
    if (zf[z].square_transitions > 0) {
      zf[z].square_transition_m = sq_len[z] / zf[z].square_transitions;
      zf[z].square_floor_m = sq_floor[z] / zf[z].square_transitions;
    }
    if (zf[z].step_only_transitions > 0) {
      zf[z].step_only_transition_m = so_len[z] / zf[z].step_only_transitions;
      zf[z].step_only_floor_m = so_floor[z] / zf[z].step_only_transitions;
    }
    out.zones.push_back(zf[z]);
  }
  return out;
}

}  // namespace spray::field
