#pragma once
// As-applied records: one polygon per open section per interval (~1 s), with the rate computed
// from what was MEASURED (transducer pressure through the nozzle model, measured speed, section
// feedback), never from what was commanded. Pure: no I/O, threads or clocks.
#include <cstdint>
#include <string>
#include <vector>

#include "spray/control/nozzle_flow.hpp"

namespace spray::record {

inline constexpr int kMaxSections = 64;

struct Point {
  double x = 0.0;  // easting [m] in the job's projected CRS
  double y = 0.0;  // northing [m]
};

// One section of the boom, across the track: lateral_m is the section's centre, + to the left of
// the direction of travel, from the boom's reference point.
struct SectionGeometry {
  double lateral_m = 0.0;
  double width_m = 0.5;
  int nozzles = 1;
};

struct BoomGeometry {
  std::vector<SectionGeometry> sections;
  control::NozzleModel nozzle;
};

// A regular boom of n equal sections of `nozzles_per_section` nozzles at `spacing_m`, centred.
BoomGeometry regular_boom(int n_sections, int nozzles_per_section, double spacing_m,
                          control::NozzleModel nozzle = {});

// What the loop measured at one instant (the plain struct the field job or the co-simulation fills).
struct AsAppliedSample {
  double t_s = 0.0;           // UTC, seconds since the Unix epoch
  double x = 0.0, y = 0.0;    // boom reference point in the job's projected CRS [m]
  double heading_rad = 0.0;   // direction of travel, math convention (0 = +x, CCW)
  double speed_mps = 0.0;     // measured ground speed
  double pressure_bar = 0.0;  // boom transducer
  double target_rate_lpha = 0.0;
  int fix_quality = 0;            // NMEA GGA quality: 0 none, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float
  std::uint64_t section_open = 0; // SectionFeedback: bit i = section i reported open
};

// The applied rate of an open section [L/ha] from measured quantities: per-nozzle flow q(p) from
// the orifice law, spread over the nozzle's spacing at the measured speed (000 eq. (1) with n = 1,
// S = spacing). 0 when closed or not moving (no area is being covered).
double applied_rate_lpha(const control::NozzleModel& nozzle, double pressure_bar, double speed_mps,
                         double nozzle_spacing_m, bool section_open) noexcept;

// One closed interval of one section.
struct AsAppliedRecord {
  std::string job_id;
  std::string rig_id;
  int section = 0;
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  double target_rate_lpha = 0.0;   // time mean over the interval
  double applied_rate_lpha = 0.0;  // volume / area over the interval
  double pressure_bar = 0.0;       // time mean
  double speed_mps = 0.0;          // time mean
  int fix_quality = 0;             // worst fix seen in the interval
  double volume_l = 0.0;           // ∫ q(p)·n dt
  double area_m2 = 0.0;            // width · distance
  std::vector<Point> ring;         // outer ring, closed (first == last), counter-clockwise
};

// Builds records from a sample stream. Intervals are aligned to multiples of interval_s in stream
// time, so a restart at an interval boundary continues the same grid. A section's strip is closed
// early when its feedback closes. Emitted records appear in take(); the caller writes them.
class IntervalAggregator {
 public:
  IntervalAggregator(BoomGeometry boom, std::string job_id, std::string rig_id, double interval_s = 1.0);

  // Feeds one sample; returns true when at least one interval closed (records are ready).
  bool add(const AsAppliedSample& s);
  // Closes every open strip at the last sample (end of job).
  void flush();
  // Moves out the records closed so far.
  std::vector<AsAppliedRecord> take();
  // End of the last interval boundary crossed (records up to here are complete).
  double last_boundary_s() const noexcept { return last_boundary_s_; }

 private:
  struct Strip {
    bool open = false;
    double t_start = 0.0;
    double sum_target = 0.0, sum_p = 0.0, sum_v = 0.0, sum_dt = 0.0;
    double volume_l = 0.0, distance_m = 0.0;
    int worst_fix = 99;
    std::vector<Point> left, right;
  };
  void close(int i, double t_end);
  Point edge(const AsAppliedSample& s, int i, bool left) const;

  BoomGeometry boom_;
  std::string job_id_, rig_id_;
  double interval_s_;
  bool have_prev_ = false;
  AsAppliedSample prev_{};
  double last_boundary_s_ = 0.0;
  std::vector<Strip> strips_;
  std::vector<AsAppliedRecord> ready_;
};

// Polygon area by the shoelace formula [m²] (signed: > 0 counter-clockwise).
double ring_area_m2(const std::vector<Point>& ring) noexcept;

}  // namespace spray::record
