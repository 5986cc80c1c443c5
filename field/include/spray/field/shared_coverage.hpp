#pragma once
// Two sprayers, one field: the coverage one rig's planner paints, as swath quads other rigs can
// paint into their own maps, and the other rigs' coverage as this planner takes it. Pure: no
// DDS, threads or clocks (the host moves the segments; daemon/dds coverage_share.hpp).
//
//  - open_runs(): the quads a boom swept between two positions, one per run of adjacent open
//    sections (the edges of adjacent sections coincide, so a run is one quad);
//  - PeerCoverage: segments from other rigs of the same job; own echo and other jobs are
//    dropped; a segment is painted once its time is at most `now − delay`, so in simulated time
//    two hosts in lockstep see each other's coverage exactly `delay` late, whatever the wall clock;
//  - two_rig_floor(): the geometric floor of the area both rigs spray: the same two true tracks
//    with instant valves, exact positions, the same coverage rule and coverage shared at once.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "spray/field/boom_footprint.hpp"
#include "spray/field/coverage_map.hpp"
#include "spray/field/field_map.hpp"
#include "spray/field/section_planner.hpp"

namespace spray::field {

struct SwathQuad {
  Vec2 l0, r0, l1, r1;  // left / right end of the run at the first and at the second position
};

// Appends to `out` the quads of the open runs swept from (antenna0, heading0) to (antenna1,
// heading1); nothing for a jump longer than max_step_m (as paint_coverage).
void open_runs(const BoomFootprint& boom, Vec2 antenna0, double heading0, Vec2 antenna1, double heading1,
               SectionMask open, std::vector<SwathQuad>& out, double max_step_m = 5.0);

struct CoverageSegment {
  std::string rig_id, job_id;
  double t_s = 0.0;       // coverage complete up to here
  bool finished = false;  // the rig's job has ended
  std::vector<SwathQuad> quads;  // local frame
};

class PeerCoverage {
 public:
  PeerCoverage(std::string own_rig_id, std::string job_id, double delay_s)
      : own_(std::move(own_rig_id)), job_(std::move(job_id)), delay_s_(delay_s) {}
  // False (and ignored) for our own echo or another job.
  bool accept(CoverageSegment s);
  // Paints every held segment with t_s ≤ now − delay into `map`; returns the quads painted.
  std::size_t paint_until(double now_s, CoverageMap& map);
  // How far the coverage of every peer seen is complete (+inf once finished; -inf: none seen),
  // and how many peers have been seen.
  double slowest_peer_s() const noexcept;
  std::size_t peers() const noexcept { return progress_.size(); }
  double delay_s() const noexcept { return delay_s_; }
  uint64_t quads_painted() const noexcept { return painted_; }
  uint64_t echoes_dropped() const noexcept { return echoes_; }

 private:
  std::string own_, job_;
  double delay_s_;
  std::map<std::string, double> progress_;
  std::vector<CoverageSegment> held_;  // in arrival order (per rig in time order)
  uint64_t painted_ = 0, echoes_ = 0;
};

// One rig's true track: the antenna pose at its samples (local frame), in time order.
struct TrackSample {
  double t_s;
  Vec2 antenna;
  double heading_rad;
};

struct TwoRigFloor {
  double both_m2 = 0.0;         // sprayable ground sprayed by both rigs
  double a_m2 = 0.0, b_m2 = 0.0;  // sprayable ground each rig sprayed
};
// Steps both tracks on one time line (a's sample times; b's pose interpolated), with one shared
// map read by SectionPlanner::wants_on one cell ahead of each nozzle line, as FieldTruth's floor.
TwoRigFloor two_rig_floor(const FieldMap& map, const BoomFootprint& boom, const SectionControlParams& rule,
                          const std::vector<TrackSample>& a, const std::vector<TrackSample>& b,
                          double cell_m = 0.1);

}  // namespace spray::field
