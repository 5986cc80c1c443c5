#pragma once
// A field in the local frame: its boundary (polygons with holes) and its prescription (zones with
// a rate in L/ha; 0 = do not spray here). Lookups go through RegionIndex. Built by field/io from
// map files, or directly in tests.
#include <string>
#include <vector>

#include "spray/field/geometry.hpp"
#include "spray/field/region_index.hpp"

namespace spray::field {

struct Zone {
  Polygon shape;
  double rate_lpha = 0.0;
  std::string name;  // the feature's id or name in the map file, for messages
};

class FieldMap {
 public:
  FieldMap() = default;
  // default_rate_lpha applies inside the boundary where no zone does (the job's target rate).
  FieldMap(std::vector<Polygon> boundary, std::vector<Zone> zones, double default_rate_lpha,
           LocalFrame frame = {});

  bool inside(Vec2 p) const noexcept { return boundary_index_.label_at(p) >= 0; }
  // Index into zones() of the zone containing p, or -1.
  int zone_at(Vec2 p) const noexcept { return zone_index_.label_at(p); }
  // The rate to apply at p: 0 outside the boundary, the zone's rate in a zone, else the default.
  double rate_at(Vec2 p) const noexcept;
  // Inside the boundary and at a rate > 0: where the sprayer should spray.
  bool sprayable(Vec2 p) const noexcept { return rate_at(p) > 0.0; }

  const std::vector<Polygon>& boundary() const noexcept { return boundary_; }
  const std::vector<Zone>& zones() const noexcept { return zones_; }
  double default_rate_lpha() const noexcept { return default_rate_lpha_; }
  double area_m2() const noexcept;  // boundary area (holes excluded)
  Box box() const noexcept { return boundary_index_.box(); }
  const LocalFrame& frame() const noexcept { return frame_; }

 private:
  std::vector<Polygon> boundary_;
  std::vector<Zone> zones_;
  double default_rate_lpha_ = 0.0;
  LocalFrame frame_;
  RegionIndex boundary_index_;
  RegionIndex zone_index_;
};

}  // namespace spray::field
