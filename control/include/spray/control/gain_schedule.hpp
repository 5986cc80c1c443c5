#pragma once
// Gain schedule (000 "Gain scheduling control", Table 3): PI(D) gains by operating point ×
// direction (opening / closing), scheduled on the pressure set point. Built and validated at
// configuration time (allocates, throws); lookups are noexcept and allocation-free.
#include <string>
#include <vector>

#include "spray/control/fopdt_identification.hpp"
#include "spray/control/pid.hpp"

namespace spray::control {

enum class ScheduleLookup {
  NearestBand,  // the band containing the set point (or the nearest one): gains change in steps
  Interpolated  // linear between band centres, held beyond the outer centres
};

// One row of the table: a pressure band and its gains (and, for the record, its FOPDT model).
struct GainBand {
  double p_from_bar = 0.0;  // band edges, either order (Table 3 writes "14–7")
  double p_to_bar = 0.0;
  PidGains gains{};
  FopdtModel model{};       // identified model of the band (optional: NaN when unknown)
};

struct GainScheduleParams {
  std::vector<GainBand> opening;  // direction +1 (u increases)
  std::vector<GainBand> closing;  // direction −1
  ScheduleLookup lookup = ScheduleLookup::Interpolated;
};

class GainSchedule {
 public:
  // Throws std::invalid_argument naming the offending row ("gain_schedule.closing[1]: ...") when a
  // direction has no rows, a band is empty (from == to) or not finite, the bands are not strictly
  // monotonic (in table order, both edges) or overlap, or a gain is not finite
  // (kp ≠ 0, ti_s > 0, td_s ≥ 0 required).
  explicit GainSchedule(GainScheduleParams params);

  PidGains gains(double p_set_bar, int direction) const noexcept;  // non-finite p: lowest band
  FopdtModel model(double p_set_bar, int direction) const noexcept;
  // Bands sorted by increasing pressure, with from < to.
  const std::vector<GainBand>& bands(int direction) const noexcept { return direction >= 0 ? opening_ : closing_; }
  ScheduleLookup lookup() const noexcept { return lookup_; }

 private:
  std::vector<GainBand> opening_, closing_;
  ScheduleLookup lookup_;
};

// 000 Table 3 (Rig B): bands 14–7 and 7–6 bar; opening Kp −3.5 %/bar Ti 1.2 s and −7, 1 s;
// closing −3.3, 1 s and −8, 1.1 s; with the model k [bar/%], τ, t_r columns.
GainScheduleParams paper000_table3(ScheduleLookup lookup = ScheduleLookup::NearestBand);

}  // namespace spray::control
