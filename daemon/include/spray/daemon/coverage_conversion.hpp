#pragma once
// Two sprayers, one field: a coverage segment (local frame) to and from the Coverage sample (the
// job's projected CRS: local + the frame's origin). Header-only, for the --sim co-simulation's
// share thread and for spray-task alike.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "spray/field/shared_coverage.hpp"
#include "spray_rig.h"

namespace spray::daemon {

// Quads from `first` on, at most MAX_COVERAGE_QUADS of them.
inline void to_dds(const field::CoverageSegment& s, std::size_t first, double oe, double on, uint32_t epsg,
                   uint64_t seq, spray_rig_Coverage& out) noexcept {
  out = spray_rig_Coverage{};
  std::memcpy(out.rig_id, s.rig_id.data(), std::min(s.rig_id.size(), sizeof out.rig_id - 1));
  std::memcpy(out.job_id, s.job_id.data(), std::min(s.job_id.size(), sizeof out.job_id - 1));
  out.seq = seq;
  out.t_ns = static_cast<int64_t>(std::llround(s.t_s * 1e9));
  out.crs_epsg = epsg;
  out.finished = s.finished;
  const std::size_t n = std::min<std::size_t>(s.quads.size() - std::min(first, s.quads.size()), spray_rig_MAX_COVERAGE_QUADS);
  out.quad_count = static_cast<uint8_t>(n);
  for (std::size_t k = 0; k < n; ++k) {
    const field::SwathQuad& q = s.quads[first + k];
    const field::Vec2 p[4] = {q.l0, q.r0, q.l1, q.r1};
    for (int i = 0; i < 4; ++i) {
      out.quads[k].x[i] = p[i].x + oe;
      out.quads[k].y[i] = p[i].y + on;
    }
  }
}

// False when the sample's CRS is not `epsg` (another field's frame).
inline bool from_dds(const spray_rig_Coverage& in, double oe, double on, uint32_t epsg,
                     field::CoverageSegment& out) {
  if (in.crs_epsg != epsg) return false;
  out.rig_id.assign(in.rig_id, strnlen(in.rig_id, sizeof in.rig_id));
  out.job_id.assign(in.job_id, strnlen(in.job_id, sizeof in.job_id));
  out.t_s = static_cast<double>(in.t_ns) * 1e-9;
  out.finished = in.finished;
  out.quads.clear();
  const std::size_t n = std::min<std::size_t>(in.quad_count, spray_rig_MAX_COVERAGE_QUADS);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& q = in.quads[k];
    auto p = [&](int i) { return field::Vec2{q.x[i] - oe, q.y[i] - on}; };
    out.quads.push_back({p(0), p(1), p(2), p(3)});
  }
  return true;
}

}  // namespace spray::daemon
