#pragma once
// The experiments, run on a RigSession, and what their analysis concludes. Each experiment
// records its own segment from rest; the analysis functions (rig_a_analysis, rig_b_analysis)
// turn the segments into figures. Where an experiment is not run (--experiments), the figure
// it would give comes from the config, and says so.
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "spray/daemon/rig_config.hpp"
#include "spray/tune/rig_a_analysis.hpp"
#include "spray/tune/rig_b_analysis.hpp"
#include "spray/tune/rig_session.hpp"

namespace spray::tune {

inline const std::vector<std::string> kRigAExperiments{"deadzone", "delay", "gain", "step", "sections"};
inline const std::vector<std::string> kRigBExperiments{"reaction"};

struct RigAExperimentParams {
  double operating_bar = std::numeric_limits<double>::quiet_NaN();  // NaN: middle of [nozzles] p_min..p_max
  double position_tolerance_bar = 0.15;
  double move_v = std::numeric_limits<double>::quiet_NaN();  // positioning drive; NaN: u_max/2
  double rest_s = 1.0;             // at rest before every command
  double after_s = 1.0;            // recorded after it
  double ramp_v_per_s = 0.25;      // (a) dead zone: slow ramp from 0 V
  double ramp_extra_s = 0.3;       // keep ramping this long after the pressure moved (for the fit)
  double live_threshold_bar = 0.05;  // "the pressure moved", on the causal filter (also ≥ 8 σ)
  double delay_pulse_s = 0.3;      // (b) delay pulses
  int delay_repeats = 3;
  double gain_dp_bar = 0.8;        // (c) each speed pulse moves the pressure about this much
  std::vector<double> gain_levels_above_c1_v{1.0, 2.5, 4.0, 5.5};
  double step_above_c1_v = 1.0;    // small step for the reaction curve: just past the dead zone
  double step_dp_bar = 0.5;        //   held until the pressure moved this much (or 3 s)
  // (e) section valves: each section closed and reopened this many times, one at a time, the
  // return valve held (0 V). Positioned first at this share of [nozzles] p_min..p_max, because a
  // closing section raises the pressure.
  int section_switches = 5;
  double section_operating_fraction = 0.25;
  double section_rest_s = 0.5;      // before each command (the pressure's baseline)
  double section_timeout_s = 3.0;   // a valve that has not reported its end by then fails the run
  double section_after_s = 0.3;     // recorded after the end was reported
};

// One section valve, both directions: command → end position (the SectionFeedback edge less half
// its frame period, as the daemon's estimator takes it), and the pressure's onset after the
// command (the dead time plus what the line fit makes of the ramp's start).
struct SectionValveMeasurement {
  int section = 0;                      // 0-based
  std::vector<double> close_samples_s, open_samples_s;
  std::vector<double> close_onset_s, open_onset_s;  // pressure onset − command, where found
  double close_s = 0.0, open_s = 0.0;   // means of the samples
  // This valve's dead time: the median of its onsets, at most its time; NaN: no onset found.
  double close_dead_s = std::numeric_limits<double>::quiet_NaN();
  double open_dead_s = std::numeric_limits<double>::quiet_NaN();
};

struct SectionTimingResults {
  double operating_bar = 0.0;
  double feedback_period_s = 0.0;
  std::vector<SectionValveMeasurement> valves;
  // The dead time: the median pressure onset of the closing and of the opening switches, averaged
  // (the line fit of a closing ramp's convex start is late, of an opening's concave start early);
  // at most the fastest valve's time. NaN: no onset found.
  double dead_time_s = std::numeric_limits<double>::quiet_NaN();
  double dead_close_s = std::numeric_limits<double>::quiet_NaN();
  double dead_open_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<Segment> switches;  // the records (kind "section_close" / "section_open")
};

// The section-valve experiment on its own (run_rig_a calls it for "sections").
SectionTimingResults run_section_timing(RigSession& s, const daemon::RigConfig& cfg, const RigAExperimentParams& ep);

struct RigAResults {
  double operating_bar = 0.0;
  std::vector<Segment> ramps, delay_pulses, gain_pulses, steps;
  std::vector<BreakawayResult> breakaway;
  std::vector<PulseResult> delay, gain;  // gain: the gain pulses plus the delay pulses
  std::vector<ValveGainFit> valve_gain;
  std::vector<IntegratingReactionCurve> reaction;
  std::optional<IntegratingReactionCurve> pi_source;  // the direction [controller.pi/pid] use
  RigAIdentification id;
  double map_slope_bar_per_deg = 0.0;  // of the config's map at the operating point
  Smc2Design smc2;
  std::optional<SectionTimingResults> sections;  // "sections" run
  std::vector<std::string> log;  // what ran, in order
};

RigAResults run_rig_a(RigSession& s, const daemon::RigConfig& cfg, const std::set<std::string>& which,
                      const RigAExperimentParams& ep, const Smc2DesignParams& dp);
// The analysis half alone (also used by run_rig_a): segments in, figures out.
void analyze_rig_a(RigAResults& r, const daemon::RigConfig& cfg, const Smc2DesignParams& dp);
RigAAnalysisParams rig_a_analysis_params(const daemon::RigConfig& cfg);

struct RigBExperimentParams {
  // Each interval [a, a + step] is measured both ways: closing a+step → a, opening a → a+step
  // (000 Table 2 rows: the step starts at the row's aperture, at rest on that direction's branch).
  std::vector<double> from_pct{30.0, 40.0, 50.0, 60.0, 70.0};
  double step_pct = 10.0;
  double pre_s = 3.0;      // at rest before each step (and the baseline of identify_fopdt)
  double post_s = 12.0;    // after it: travel (2 s) + dead time + ~5 τ
  double settle_s = 10.0;  // after a positioning move
  bool home = true;        // drive fully open (the low-pressure end stop) first: the aperture is
                           // not measured, the shaper's estimate starts there
};

struct RigBResults {
  std::vector<Segment> steps;
  std::vector<ReactionStep> reaction;
  std::vector<BandTuning> opening, closing;
  control::FopdtModel mean_all{}, mean_opening{}, mean_closing{};
  control::PidGains pi_all{}, pi_opening{}, pi_closing{};
  double detune = 1.0;
  std::vector<std::string> log;
};

RigBResults run_rig_b(RigSession& s, const daemon::RigConfig& cfg, const std::set<std::string>& which,
                      const RigBExperimentParams& ep, const RigBAnalysisParams& ap);
void analyze_rig_b(RigBResults& r, const RigBAnalysisParams& ap, const daemon::RigConfig& cfg);
// The config's [filters] and the given method and detuning.
RigBAnalysisParams rig_b_analysis_params(const daemon::RigConfig& cfg, control::FopdtMethod method, double detune);

}  // namespace spray::tune
