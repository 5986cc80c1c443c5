#include "spray/field/shared_coverage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace spray::field {

void open_runs(const BoomFootprint& boom, Vec2 antenna0, double heading0, Vec2 antenna1, double heading1,
               SectionMask open, std::vector<SwathQuad>& out, double max_step_m) {
  if (open == 0 || norm(antenna1 - antenna0) > max_step_m) return;
  std::array<Vec2, kMaxSections + 1> e0{}, e1{};
  boom.edges(antenna0, heading0, e0);
  boom.edges(antenna1, heading1, e1);
  const int n = boom.sections();
  for (int i = 0; i < n;) {
    if (((open >> i) & 1u) == 0) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < n && ((open >> (j + 1)) & 1u)) ++j;
    const auto l = static_cast<std::size_t>(i), r = static_cast<std::size_t>(j) + 1;
    out.push_back({e0[l], e0[r], e1[l], e1[r]});
    i = j + 1;
  }
}

bool PeerCoverage::accept(CoverageSegment s) {
  if (s.rig_id == own_ || s.job_id != job_) {
    ++echoes_;
    return false;
  }
  double& p = progress_.try_emplace(s.rig_id, -std::numeric_limits<double>::infinity()).first->second;
  p = s.finished ? std::numeric_limits<double>::infinity() : std::max(p, s.t_s);
  if (!s.quads.empty()) held_.push_back(std::move(s));
  return true;
}

std::size_t PeerCoverage::paint_until(double now_s, CoverageMap& map) {
  const double until = now_s - delay_s_;
  std::size_t n = 0;
  auto keep = held_.begin();
  for (auto it = held_.begin(); it != held_.end(); ++it) {
    if (it->t_s <= until) {
      for (const auto& q : it->quads) map.paint_quad(q.l0, q.r0, q.l1, q.r1);
      n += it->quads.size();
    } else {
      if (keep != it) *keep = std::move(*it);
      ++keep;
    }
  }
  held_.erase(keep, held_.end());
  painted_ += n;
  return n;
}

double PeerCoverage::slowest_peer_s() const noexcept {
  if (progress_.empty()) return -std::numeric_limits<double>::infinity();
  double m = std::numeric_limits<double>::infinity();
  for (const auto& [rig, t] : progress_) m = std::min(m, t);
  return m;
}

namespace {
// Pose at t, linear between samples, held at either end.
struct TrackCursor {
  const std::vector<TrackSample>& s;
  std::size_t k = 0;
  TrackSample at(double t) {
    if (t <= s.front().t_s) return s.front();
    while (k + 1 < s.size() && s[k + 1].t_s < t) ++k;
    if (k + 1 >= s.size()) return s.back();
    const TrackSample &a = s[k], &b = s[k + 1];
    const double w = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1.0;
    return {t, a.antenna + w * (b.antenna - a.antenna),
            a.heading_rad + w * std::remainder(b.heading_rad - a.heading_rad, 2.0 * M_PI)};
  }
};
}  // namespace

TwoRigFloor two_rig_floor(const FieldMap& map, const BoomFootprint& boom, const SectionControlParams& rule,
                          const std::vector<TrackSample>& a, const std::vector<TrackSample>& b, double cell_m) {
  TwoRigFloor out;
  if (a.empty() || b.empty()) return out;
  const SectionPlanner planner(map, boom, rule);
  CoverageMap shared(cell_m), own_a(cell_m), own_b(cell_m);
  const int n = boom.sections();
  struct Rig {
    TrackCursor cur;
    CoverageMap& own;
    std::array<Vec2, kMaxSections + 1> prev{};
    std::array<bool, kMaxSections> on{};
    bool first = true;
  };
  std::array<Rig, 2> rigs{Rig{{a}, own_a}, Rig{{b}, own_b}};
  const double t0 = std::min(a.front().t_s, b.front().t_s), t1 = std::max(a.back().t_s, b.back().t_s);
  const double dt = 0.02;  // 5.6 cm at 2.8 m/s: finer than a cell
  std::array<Vec2, kMaxSections + 1> e{};
  for (double t = t0; t <= t1 + 1e-9; t += dt)
    for (Rig& r : rigs) {
      const TrackSample p = r.cur.at(t);
      boom.edges(p.antenna, p.heading_rad, e);
      // The state read one cell ahead at the last step sprays the stroke to here (instant valves).
      const Vec2 ahead = cell_m * heading_vector(p.heading_rad);
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!r.first && r.on[k] && norm(e[k] - r.prev[k]) > 1e-9) {
          shared.paint_quad(r.prev[k], r.prev[k + 1], e[k], e[k + 1]);
          r.own.paint_quad(r.prev[k], r.prev[k + 1], e[k], e[k + 1]);
        }
      }
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        r.on[k] = planner.wants_on(i, e[k] + ahead, e[k + 1] + ahead, shared);
      }
      r.prev = e;
      r.first = false;
    }
  const double cell2 = cell_m * cell_m;
  own_a.for_each_painted([&](Vec2 p, int) {
    if (!map.sprayable(p)) return;
    out.a_m2 += cell2;
    if (own_b.count_at(p) > 0) out.both_m2 += cell2;
  });
  own_b.for_each_painted([&](Vec2 p, int) {
    if (map.sprayable(p)) out.b_m2 += cell2;
  });
  return out;
}

}  // namespace spray::field
