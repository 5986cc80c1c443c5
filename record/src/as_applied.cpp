#include "spray/record/as_applied.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace spray::record {
namespace {

// Drops points that lie within tol of the line through their kept neighbours: a straight strip
// keeps its two ends, a curved one keeps its shape (tol = 1 mm, below any GNSS error).
std::vector<Point> drop_collinear(const std::vector<Point>& in, double tol = 1e-3) {
  if (in.size() <= 2) return in;
  std::vector<Point> out{in.front()};
  for (std::size_t i = 1; i + 1 < in.size(); ++i) {
    const Point& a = out.back();
    const Point& c = in[i + 1];
    const double len = std::hypot(c.x - a.x, c.y - a.y);
    const double dev = len > 0.0 ? std::abs((c.x - a.x) * (in[i].y - a.y) - (c.y - a.y) * (in[i].x - a.x)) / len
                                 : std::hypot(in[i].x - a.x, in[i].y - a.y);
    if (dev > tol) out.push_back(in[i]);
  }
  out.push_back(in.back());
  return out;
}

}  // namespace

BoomGeometry regular_boom(int n_sections, int nozzles_per_section, double spacing_m,
                          control::NozzleModel nozzle) {
  BoomGeometry b;
  b.nozzle = nozzle;
  const double w = nozzles_per_section * spacing_m;
  const double total = n_sections * w;
  for (int i = 0; i < n_sections; ++i) {
    // Section 0 is the leftmost, as on the boom's section switch box.
    b.sections.push_back({total / 2.0 - w * (i + 0.5), w, nozzles_per_section});
  }
  return b;
}

double applied_rate_lpha(const control::NozzleModel& nozzle, double pressure_bar, double speed_mps,
                         double nozzle_spacing_m, bool section_open) noexcept {
  if (!section_open) return 0.0;
  return control::rate_lpha_from_flow(nozzle.flow_lpm(pressure_bar), speed_mps, nozzle_spacing_m, 1);
}

IntervalAggregator::IntervalAggregator(BoomGeometry boom, std::string job_id, std::string rig_id,
                                       double interval_s)
    : boom_(std::move(boom)),
      job_id_(std::move(job_id)),
      rig_id_(std::move(rig_id)),
      interval_s_(interval_s),
      strips_(boom_.sections.size()) {}

Point IntervalAggregator::edge(const AsAppliedSample& s, int i, bool left) const {
  const SectionGeometry& g = boom_.sections[static_cast<std::size_t>(i)];
  const double off = g.lateral_m + (left ? 0.5 : -0.5) * g.width_m;
  // Left of travel is heading + 90°.
  return {s.x - std::sin(s.heading_rad) * off, s.y + std::cos(s.heading_rad) * off};
}

void IntervalAggregator::close(int i, double t_end) {
  Strip& st = strips_[static_cast<std::size_t>(i)];
  if (!st.open) return;
  st.open = false;
  if (st.left.size() < 2 || st.sum_dt <= 0.0) return;  // no movement recorded: no polygon
  const SectionGeometry& g = boom_.sections[static_cast<std::size_t>(i)];
  AsAppliedRecord r;
  r.job_id = job_id_;
  r.rig_id = rig_id_;
  r.section = i;
  r.t_start_s = st.t_start;
  r.t_end_s = t_end;
  r.target_rate_lpha = st.sum_target / st.sum_dt;
  r.pressure_bar = st.sum_p / st.sum_dt;
  r.speed_mps = st.sum_v / st.sum_dt;
  r.fix_quality = st.worst_fix == 99 ? 0 : st.worst_fix;
  r.volume_l = st.volume_l;
  r.area_m2 = g.width_m * st.distance_m;
  r.applied_rate_lpha = r.area_m2 > 0.0 ? r.volume_l / (r.area_m2 * 1e-4) : 0.0;
  // Ring: right edge forward, left edge back; CCW for travel along +heading.
  const std::vector<Point> right = drop_collinear(st.right), left = drop_collinear(st.left);
  r.ring.reserve(left.size() + right.size() + 1);
  for (const Point& p : right) r.ring.push_back(p);
  for (auto it = left.rbegin(); it != left.rend(); ++it) r.ring.push_back(*it);
  r.ring.push_back(r.ring.front());
  if (r.area_m2 > 0.0) ready_.push_back(std::move(r));
}

bool IntervalAggregator::add(const AsAppliedSample& s) {
  const std::size_t before = ready_.size();
  if (!have_prev_) {
    have_prev_ = true;
    prev_ = s;
    last_boundary_s_ = std::floor(s.t_s / interval_s_) * interval_s_;
    return false;
  }
  const double dt = s.t_s - prev_.t_s;
  if (!(dt > 0.0)) return false;  // repeated or backwards timestamps: ignored
  // A boundary crossed between prev and s closes every strip at prev (the last point inside).
  const double boundary = std::floor(s.t_s / interval_s_) * interval_s_;
  const bool crossed = boundary > last_boundary_s_;
  const int n = static_cast<int>(strips_.size());
  // The step prev→s is attributed to prev's state (zero-order hold of the measurement).
  const double dist = std::hypot(s.x - prev_.x, s.y - prev_.y);
  for (int i = 0; i < n; ++i) {
    Strip& st = strips_[static_cast<std::size_t>(i)];
    const bool was_open = (prev_.section_open >> i) & 1U;
    if (was_open) {
      if (!st.open) {
        st = Strip{};
        st.open = true;
        st.t_start = prev_.t_s;
        st.left.push_back(edge(prev_, i, true));
        st.right.push_back(edge(prev_, i, false));
      }
      const SectionGeometry& g = boom_.sections[static_cast<std::size_t>(i)];
      st.sum_dt += dt;
      st.sum_target += prev_.target_rate_lpha * dt;
      st.sum_p += prev_.pressure_bar * dt;
      st.sum_v += prev_.speed_mps * dt;
      st.volume_l += boom_.nozzle.flow_lpm(prev_.pressure_bar) * g.nozzles * dt / 60.0;
      st.distance_m += dist;
      st.worst_fix = std::min(st.worst_fix, prev_.fix_quality);
      st.left.push_back(edge(s, i, true));
      st.right.push_back(edge(s, i, false));
    }
    const bool now_open = (s.section_open >> i) & 1U;
    if (st.open && (crossed || !now_open)) close(i, s.t_s);
  }
  if (crossed) last_boundary_s_ = boundary;
  prev_ = s;
  return ready_.size() > before || crossed;
}

void IntervalAggregator::flush() {
  for (int i = 0; i < static_cast<int>(strips_.size()); ++i) close(i, prev_.t_s);
}

std::vector<AsAppliedRecord> IntervalAggregator::take() { return std::exchange(ready_, {}); }

double ring_area_m2(const std::vector<Point>& ring) noexcept {
  double a = 0.0;
  for (std::size_t i = 0; i + 1 < ring.size(); ++i) a += ring[i].x * ring[i + 1].y - ring[i + 1].x * ring[i].y;
  return 0.5 * a;
}

}  // namespace spray::record
