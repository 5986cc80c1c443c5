#pragma once
// Section and rate planner: from a GNSS fix, the coverage so far and the field map, which sections
// should be open and at what rate, and WHEN — as time-tagged commands ("these sections at time
// T", "this rate from time T"), T found to a few cm along the track, so a daemon that knows its
// own lead can make the valves pass half travel at T. Pure: time is the fix's time stamp.
//
// Rules (AgOpenGPS-like, per section, evaluated where the section will be at T):
//  - off outside the boundary, in a hole or over a 0-rate zone; a section partly out follows the
//    rule: EitherEdgeOut (off as soon as one end is out) or BothEdgesOut (off once both are);
//  - off over covered ground: covered fraction of its nozzle line ≥ coverage_threshold;
//  - on over uncovered ground inside;
//  - the operator always wins: in Manual mode the operator's mask is the command; in Auto the
//    planner's wish is ANDed with the operator's enabled sections and the master switch, so a
//    section (or the master) turned off by hand stays off.
#include <cstdint>
#include <vector>

#include "spray/field/boom_footprint.hpp"
#include "spray/field/coverage_map.hpp"
#include "spray/field/field_map.hpp"

namespace spray::field {

using SectionMask = uint64_t;  // bit i = section i + 1 (as the daemon's)

enum class PartlyOutRule : uint8_t { EitherEdgeOut, BothEdgesOut };
enum class SectionMode : uint8_t { Auto, Manual };

struct SectionControlParams {
  double coverage_threshold = 0.5;   // covered fraction of a section's width that turns it off
  PartlyOutRule partly_out = PartlyOutRule::EitherEdgeOut;
  double lookahead_on_margin_s = 0.0;   // extra look-ahead beyond the daemon's lead, s
  double lookahead_off_margin_s = 0.0;
  double horizon_s = 0.15;              // how far past the lead each fix looks (> the fix period)
  double scan_step_m = 0.2;             // coarse scan step along the track before bisection
  double resolution_m = 0.01;           // switch time found to this distance along the track
  double min_speed_mps = 0.3;           // below: no switching is planned (sections hold)
  // A fix that undoes a section's last planned switch and switches it back again within this
  // distance is noise (2 cm, 0.2° at the boom's end move the line a few cm): no reversal is sent.
  double reversal_min_m = 0.3;
  // A section running along a covered edge at the threshold flips with each fix's noise, and
  // every flip is a pressure step on the whole boom, closer than a compensation plan can follow.
  // A closed section reopens no sooner than this far after it closed (staying closed never
  // sprays outside; a close is never held back). 0: off.
  double reopen_min_m = 0.0;
};
// Throws std::invalid_argument("section_control.<key>: ...").
void validate(const SectionControlParams& p);

struct Fix {
  double t_s = 0.0;          // time of the position (the task's time base; see docs/field-job.md)
  Vec2 antenna{};            // local frame, m
  double heading_rad = 0.0;  // clockwise from north
  double speed_mps = 0.0;
};

// What the daemon needs ahead of T, per section and for the rate (its Status publishes it).
struct Leads {
  std::vector<double> open_s, close_s;  // per section; empty = the scalar below for every section
  double section_open_s = 0.0, section_close_s = 0.0;
  double rate_s = 0.0;                  // the pressure move's lead (hydraulic)
  double open(int i) const noexcept { return i < static_cast<int>(open_s.size()) ? open_s[i] : section_open_s; }
  double close(int i) const noexcept { return i < static_cast<int>(close_s.size()) ? close_s[i] : section_close_s; }
};

struct OperatorInput {
  SectionMode mode = SectionMode::Auto;
  bool master_on = true;
  SectionMask enabled = ~SectionMask{0};  // sections the operator has not switched off
};

struct TimedSections {
  double t_s;          // when the valves should pass half travel
  SectionMask mask;    // the full boom mask from then on
};
struct TimedRate {
  double t_s;          // from when the rate applies under the boom
  double rate_lpha;
};

struct PlanOutput {
  // In time order; empty = no change planned in the horizon. A switch planned before one sent
  // earlier re-sends that later command with the mask corrected for it, at the same T: a later
  // command for the same T replaces the earlier one (spray-task's queue and the daemon's).
  std::vector<TimedSections> sections;
  std::vector<TimedRate> rates;
};

class SectionPlanner {
 public:
  SectionPlanner(const FieldMap& map, const BoomFootprint& boom, SectionControlParams params);

  // One fix: plans the switches that fall in [t + lead, t + lead + horizon]. Speed ≤ min: none.
  // `coverage` is painted by the caller from the sections' actual state (paint_coverage).
  PlanOutput plan(const Fix& fix, const CoverageMap& coverage, const Leads& leads,
                  const OperatorInput& op);
  // The state the planner last asked for (what the daemon will have at the last T).
  SectionMask planned_mask() const noexcept { return mask_; }
  double planned_rate_lpha() const noexcept { return rate_; }

  // Would section i spray, its nozzle line at (left, right)? The rule above, operator aside;
  // coverage is read along the line moved by `ahead` (field_truth reads it a cell ahead).
  bool wants_on(int i, Vec2 left, Vec2 right, const CoverageMap& coverage, Vec2 ahead = {}) const noexcept;
  // The boom's rate at a position: the width-weighted mean of the section centres' rates (> 0).
  double rate_for(Vec2 antenna, double heading_rad) const noexcept;

 private:
  // First time in [t0, t1] where f(τ) differs from `now`, to params_.resolution_m; NaN if none.
  template <class F>
  double first_change(F&& f, bool now_value, double t0, double t1, double speed) const;
  const FieldMap& map_;
  const BoomFootprint& boom_;
  SectionControlParams params_;
  SectionMask mask_ = 0;
  double rate_ = -1.0;
  std::vector<double> last_switch_t_;  // per section: T of the last planned switch
  struct Switch {
    double t;
    int section;
    bool on;
  };
  // Switches planned for a T not yet reached by the fixes: the full-boom mask of a command at T
  // is mask_ with the switches after T undone.
  std::vector<Switch> pending_;
  SectionMask mask_at(double t_s) const noexcept;
  double last_rate_t_ = -1e300;
};

// Paint the quads the open sections swept between two boom positions (open = `open` mask, as
// SectionFeedback reports it). A jump longer than max_step_m (a fix gap) paints nothing.
void paint_coverage(CoverageMap& map, const BoomFootprint& boom, Vec2 antenna0, double heading0,
                    Vec2 antenna1, double heading1, SectionMask open, double max_step_m = 5.0);

}  // namespace spray::field
