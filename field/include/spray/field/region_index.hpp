#pragma once
// Point-in-polygon lookup for a set of non-overlapping labelled polygons (the field boundary, the
// prescription zones): each ring edge is binned into horizontal strips, so a query tests only the
// edges of its strip (even-odd rule). Cost per query grows with the edges crossing one strip,
// not with the number of polygons or the field's size. Build once; queries do not allocate.
#include <cstdint>
#include <vector>

#include "spray/field/geometry.hpp"

namespace spray::field {

class RegionIndex {
 public:
  RegionIndex() = default;
  // label[i] belongs to polygons[i]; strip_m: strip height (a few metres).
  RegionIndex(const std::vector<Polygon>& polygons, const std::vector<int>& labels,
              double strip_m = 4.0);
  // The label of the polygon containing q, or -1. A point in a hole is in none.
  int label_at(Vec2 q) const noexcept;
  bool empty() const noexcept { return strips_.empty(); }
  const Box& box() const noexcept { return box_; }

 private:
  struct Edge {
    double x0, y0, x1, y1;
    int poly;  // index into labels_
  };
  std::vector<std::vector<Edge>> strips_;
  std::vector<int> labels_;
  mutable std::vector<uint8_t> parity_;   // scratch, one per polygon (not thread-safe)
  mutable std::vector<int> touched_;
  Box box_{};
  double strip_m_ = 4.0;
};

}  // namespace spray::field
