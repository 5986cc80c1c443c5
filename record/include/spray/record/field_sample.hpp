#pragma once
// The field job's quantities turned into the record's, shared by the co-simulation and spray-task:
// the boom's sections from the planner's edge offsets, one sample per fix from what was measured,
// and the cell rows that repaint a coverage map from the resumed polygons. Pure.
#include <cstdint>
#include <vector>

#include "spray/record/as_applied.hpp"
#include "spray/record/job_record.hpp"

namespace spray::record {

// edges_right_m: the n + 1 section edges' offsets from the antenna, + right, leftmost first;
// antenna_lateral_m: the boom centre to the right of the antenna. A section that
// nozzles_per_section leaves out has one nozzle.
BoomGeometry boom_from_edges(const std::vector<double>& edges_right_m, double antenna_lateral_m,
                             const std::vector<int>& nozzles_per_section, const control::NozzleModel& nozzle);

// What was measured at one fix. Commands never go in: the pressure is the transducer's, the
// speed the measured one, the mask the sections' feedback.
struct MeasuredFix {
  double t_s = 0.0;                  // UTC, seconds since the Unix epoch
  Point boom_centre;                 // projected CRS [m]
  double heading_cw_rad = 0.0;       // grid heading, clockwise from north (the field planner's)
  double speed_mps = 0.0;
  double pressure_bar = 0.0;
  double target_rate_lpha = 0.0;
  int fix_quality = 0;               // GGA quality
  std::uint64_t section_feedback = 0;
};
AsAppliedSample measured_sample(const MeasuredFix& m) noexcept;

// One row of cells inside the recorded area: centre line y, from x0 to x1, in a local frame
// (projected minus origin).
struct CellRow {
  double y = 0.0, x0 = 0.0, x1 = 0.0;
};
// Even-odd scanline fill over outer rings and holes along rows of cell_m: every cell centre inside
// the polygons lies in exactly one row's span.
std::vector<CellRow> cell_rows(const std::vector<Polygon>& projected, Point origin, double cell_m);

}  // namespace spray::record
