#pragma once
// The boom's footprint on the ground: sections left to right, their widths, and where the boom
// sits relative to the GNSS antenna. Pure geometry.
#include <span>
#include <vector>

#include "spray/field/geometry.hpp"

namespace spray::field {

inline constexpr int kMaxSections = 64;

struct BoomGeometry {
  std::vector<double> section_widths_m{3, 3, 3, 3, 3, 3, 3, 3};  // section 1 = leftmost
  double antenna_to_boom_m = 0.0;   // boom (nozzle line) behind the antenna along the track, m
  double antenna_lateral_m = 0.0;   // boom centre to the right of the antenna, m
};
// Throws std::invalid_argument("<who>.<field>: ...") on no/too many sections or a width ≤ 0.
void validate(const BoomGeometry& g, const char* who = "boom");

struct SectionEdges {
  Vec2 left, right;  // the section's outer nozzle-line ends on the ground
};

class BoomFootprint {
 public:
  explicit BoomFootprint(BoomGeometry g);  // validates
  int sections() const noexcept { return static_cast<int>(lateral_.size()) - 1; }
  double width_m() const noexcept { return lateral_.back() - lateral_.front(); }
  double section_width_m(int i) const noexcept { return lateral_[i + 1] - lateral_[i]; }
  // Lateral offset of edge k (k = 0 the boom's left end … sections() the right end) from the
  // antenna, m, positive right. Adjacent sections share an edge exactly (no gap, no double paint).
  double edge_offset_m(int k) const noexcept { return lateral_[k]; }
  // The boom's centre line point behind an antenna at `antenna`, heading clockwise from north.
  Vec2 boom_centre(Vec2 antenna, double heading_rad) const noexcept;
  // Ground position of edge k.
  Vec2 edge(int k, Vec2 antenna, double heading_rad) const noexcept;
  // All sections() + 1 edges; out.size() must be ≥ sections() + 1.
  void edges(Vec2 antenna, double heading_rad, std::span<Vec2> out) const noexcept;
  SectionEdges section(int i, Vec2 antenna, double heading_rad) const noexcept {
    return {edge(i, antenna, heading_rad), edge(i + 1, antenna, heading_rad)};
  }
  const BoomGeometry& geometry() const noexcept { return g_; }

 private:
  BoomGeometry g_;
  std::vector<double> lateral_;  // sections()+1 edge offsets, left to right
};

}  // namespace spray::field
