#pragma once
// The field-job figures (benchmarks.md "Field-job figures") from the simulator's TRUE vehicle
// pose and TRUE section-valve open fractions, never from the task's own coverage map: switch
// position error, overlap / skip / outside, the geometric floor (the same route with ideal
// switching: instant valves, exact position, the same rule), rate per zone with its transitions,
// volume against prescription. Pure: fed one sample per step by the simulation.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "spray/field/boom_footprint.hpp"
#include "spray/field/coverage_map.hpp"
#include "spray/field/field_map.hpp"
#include "spray/field/section_planner.hpp"

namespace spray::field {

struct TruthSample {
  double t_s = 0.0;
  Vec2 antenna{};
  double heading_rad = 0.0;
  double speed_mps = 0.0;
  double leg_speed_mps = 0.0;            // the route leg's speed: the label of switch errors
  std::span<const double> open_fraction; // per section, 0..1
  double nozzle_flow_lpm = 0.0;          // one fully open nozzle at the true pressure
};

struct Percentiles {
  double p50 = 0, p95 = 0, max = 0;
  int n = 0;
};
struct SwitchErrorAtSpeed {
  double speed_mps = 0;
  Percentiles abs_m;        // |error|
  double mean_signed_m = 0; // + late
  int unmatched = 0;        // ideal switches with no valve crossing within 2 s
};
struct ZoneFigures {
  std::string name;
  double rate_lpha = 0;
  double rate_error_pct = 0;      // area-weighted, outside transitions and overlaps
  double area_m2 = 0;             // sprayed once, fully open, outside transitions
  double transition_m = 0;        // mean over crossings into this zone
  double transition_floor_m = 0;  // mean hydraulic floor of those crossings
  double worst_ratio = 0;         // max transition / floor
  int transitions = 0;
  // One boom pressure: where the sections are over zones of different rates, the best it can do
  // is their width-weighted mean (what the planner asks). Its own distance outside ±5 % at each
  // crossing, and its area-weighted rate error: floors that no valve timing removes.
  double single_pressure_floor_m = 0;  // mean over the crossings above
  double rate_error_floor_pct = 0;
  // Crossings the whole boom makes at once (single-pressure floor ≤ 0.1 m): the hydraulic case.
  int square_transitions = 0;
  double square_transition_m = 0, square_floor_m = 0;
  // ... of which none had a section of the boom switch within the window (no section-change
  // move in the transition): the law's own response to the rate step.
  int step_only_transitions = 0;
  double step_only_transition_m = 0, step_only_floor_m = 0;
  // The one boom pressure through the valve: the floor the transition target is judged against
  // (mean over the crossings of ZoneCrossing::combined_floor_m).
  double combined_floor_m = 0;
};
struct ZoneCrossing {  // one section crossing a zone line (diagnosis)
  int section = 0, zone_from = -1, zone_to = -1;
  double speed_mps = 0, length_m = 0, hydraulic_floor_m = 0, single_pressure_floor_m = 0;
  double start_m = 0;  // first sample outside ±5 %, m along the track from the line (- before)
  Vec2 where{};
  bool section_change = false;  // a section of the boom switched within the window
  double t_s = 0;               // when the section centre crossed the line (diagnosis)
  // Both floors at once: the planner's one-pressure ask (the width-weighted mean) followed by a
  // valve at its full-drive speed, led by the best constant lead for this section; its distance
  // outside ±5 %, and at least the hydraulic floor (which also counts the dead time).
  double combined_floor_m = 0;
};
struct SwitchEvent {  // one ideal switch and the valve's crossing matched to it
  int section = 0;
  bool on = false;
  double t_s = 0, speed_mps = 0, error_m = 0;  // error NaN: no crossing within 2 s
  Vec2 where{};
};
struct FieldFigures {
  std::vector<SwitchEvent> worst;  // the largest |error| (diagnosis)
  double field_area_m2 = 0;
  std::vector<SwitchErrorAtSpeed> switch_error;
  double overlap_pct = 0, skip_pct = 0, outside_pct = 0;
  double floor_overlap_pct = 0, floor_skip_pct = 0, floor_outside_pct = 0;
  std::vector<ZoneFigures> zones;
  double volume_l = 0, prescribed_volume_l = 0;
  std::vector<ZoneCrossing> crossings;
};

// Seconds the valve needs between the pressures of two rates at a speed (full drive, dead time
// and dead zone, on the model): the hydraulic floor of a transition, × speed in metres.
using HydraulicFloor = std::function<double(double rate_from, double rate_to, double speed_mps)>;
// Seconds of the valve's full-drive travel between the pressures of two rates at a speed (no dead
// time), on the model: how fast one boom pressure can follow its ask.

class FieldTruth {
 public:
  FieldTruth(const FieldMap& map, const BoomFootprint& boom, std::vector<int> nozzles_per_section,
             const SectionControlParams& rule, double cell_m = 0.1);
  void step(const TruthSample& s);
  // valve_travel empty: the combined floor is the larger of the hydraulic and one-pressure floors.
  FieldFigures figures(const HydraulicFloor& floor, const HydraulicFloor& valve_travel = {}) const;

  const CoverageMap& coverage() const noexcept { return actual_; }
  const CoverageMap& floor_coverage() const noexcept { return floor_; }
  // As-applied samples (for maps): section centre, applied rate L/ha, fully open.
  struct RateSample {
    Vec2 p;
    float rate_lpha;
    float fraction;
    int zone;        // FieldMap::zone_at of the centre (-1 none)
    double s_m;      // distance travelled by the section centre
    bool sprayable;
    float speed_mps;
    float boom_rate_lpha;  // the one boom pressure's best here (SectionPlanner::rate_for)
    int open_sections;     // sections ≥ 50 % open then (a change is a compensation move)
    double t_s;            // simulated time of the sample (diagnosis)
  };
  const std::vector<std::vector<RateSample>>& rate_samples() const noexcept { return samples_; }

 private:
  // ZoneCrossing::combined_floor_m before the hydraulic floor's max, over log[lo..hi].
  double one_pressure_through_valve(const std::vector<RateSample>& log, std::size_t lo, std::size_t hi,
                                    double rate_ref, const HydraulicFloor& travel, double v) const;
  struct Event {
    double t;
    bool on;
    double speed;
    Vec2 where{};
  };
  const FieldMap& map_;
  const BoomFootprint& boom_;
  std::vector<int> nozzles_;
  SectionPlanner rule_;  // its wants_on() is the coverage rule
  CoverageMap actual_, floor_;
  bool first_ = true;
  TruthSample prev_{};
  std::vector<double> prev_fraction_;
  std::vector<bool> ideal_prev_, floor_state_;
  std::vector<Vec2> prev_edges_;
  std::vector<std::vector<Event>> ideal_events_, valve_events_, floor_pending_;
  std::vector<std::vector<RateSample>> samples_;
  std::vector<double> s_centre_;
  std::vector<Vec2> prev_centre_;
  double volume_l_ = 0.0;
};

Percentiles percentiles(std::vector<double> v);

}  // namespace spray::field
