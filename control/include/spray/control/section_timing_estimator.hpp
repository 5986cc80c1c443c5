#pragma once

#include <algorithm>
// Each section valve's timing, measured online: for every section and direction the time from
// the section command to the end-position feedback (SectionFeedback), with a plausible range
// that starts from the config (told) or from a cautious prior (not told: anything from instant
// to prior_max_s) and shrinks as switches are measured. The range is what the section-change
// compensation plans for (bounds()), the supervisor judges a valve's mismatch against
// (overdue()), and the task controller's lead is computed from (half_travel_s()).
// The feedback is read on its frame period: a sample is the edge seen less half a period, its
// uncertainty half a period. The dead time before the ramp cannot be told apart from the travel
// by the end-position switches: it is the told one, or taken within [0, dead_max_s] until the
// pressure's onset has shown it (pressure_onset(): the ramp's start in the nozzles the pressure
// shows, extrapolated back from a line fit; then the window narrows to what the onsets bound).
// Pure: times are passed in; fixed-size state, no allocation after construction.
#include <array>
#include <cstdint>

namespace spray::control {

using SectionBits = std::uint64_t;  // bit i = section i
inline constexpr int kMaxTimedSections = 64;

struct SectionTimingParams {
  double told_total_s = -1.0;       // command → end position from the config; < 0: not told
  double told_dead_s = -1.0;        // dead time from the config; < 0: not told
  double prior_max_s = 2.0;         // not told: no valve is slower than this
  double dead_max_s = 0.1;          // not told: the dead time is at most this
  double feedback_period_s = 0.02;  // SectionFeedback frame period
  double margin_frac = 0.1;         // uncertainty floor once measured: this share ...
  double margin_s = 0.02;           //   ... or this, whichever is more
  double blend = 0.3;               // weight of a new sample once 1/n is below it (tracks wear)
  // Supervisor: a travelling valve is overdue beyond its range's top × (1 + frac) + margin; a
  // mismatch that no command explains (a valve leaving its end) after mismatch_deadline_s.
  double mismatch_deadline_s = 0.75;
  double mismatch_margin_frac = 0.25;
  double mismatch_margin_s = 0.1;
  // Maintenance: slower than slow_bound_s (0: off), or slower than the job's first measurement
  // by slow_share and at least slow_min_s.
  double slow_bound_s = 0.0;
  double slow_share = 0.3;
  double slow_min_s = 0.1;
  // Told per section and direction, command → end position (what spray-tune measures); < 0:
  // that valve falls back to told_total_s. A told valve is trusted as told_total_s is.
  std::array<double, kMaxTimedSections> told_open_s = filled(-1.0);
  std::array<double, kMaxTimedSections> told_close_s = filled(-1.0);
  // Told dead time per section and direction, command → start of the ramp; < 0: that valve
  // takes told_dead_s (or, not told either, its window).
  std::array<double, kMaxTimedSections> told_open_dead_s = filled(-1.0);
  std::array<double, kMaxTimedSections> told_close_dead_s = filled(-1.0);

  static constexpr std::array<double, kMaxTimedSections> filled(double x) noexcept {
    std::array<double, kMaxTimedSections> a{};
    a.fill(x);
    return a;
  }
};

// One section, one direction.
struct ValveTiming {
  int switches = 0;             // measured so far
  double total_s = 0.0;         // estimate, command → end position
  double uncertainty_s = 0.0;   // half-width of the plausible range
  double dead_s = 0.0;          // dead time estimate (told, or the middle of its range)
  double first_total_s = 0.0;   // the first measured sample (the job's start)
  double last_sample_s = 0.0;
  double spread_s = 0.0;        // running mean |innovation|
  // Wear: the estimate is a level at the last switch and a rate per second of run time, so a
  // valve that keeps slowing is predicted where it is now, not where its mean was.
  double level_s = 0.0;
  double rate_per_s = 0.0;
  double last_t_s = 0.0;        // run time of the last measured switch
  // The told time, within the frame grid and the margin of the estimate: planned as told.
  bool confirms_told = false;
  double told_s = -1.0;
  // A steady valve (no rate): it reached its end no later than each edge, so no sooner than the
  // latest edge less a frame; less the margin, that bounds it from below (lo_floor_s, 0: none).
  double grid_lo_s = 0.0;
  double lo_floor_s = 0.0;
  double lo() const noexcept {
    if (confirms_told) return told_s;
    const double lo = total_s > uncertainty_s ? total_s - uncertainty_s : 0.0;
    return std::clamp(lo_floor_s, lo, std::max(lo, total_s));
  }
  double hi() const noexcept { return confirms_told ? told_s : total_s + uncertainty_s; }
  double switch_s() const noexcept { return total_s > dead_s ? total_s - dead_s : 0.0; }
  // Dead time from the pressure's onset (pressure_onset()): the earliest and latest it can be
  // (the return valve at its earliest / latest plausible delay), blended over the changes.
  int dead_switches = 0;           // changes with an onset fitted
  int dead_early_n = 0, dead_late_n = 0;
  bool dead_solo = true;           // every onset came from a change of this valve alone
  double dead_early_s = 0.0, dead_late_s = 0.0;
  double dead_spread_s = 0.0;      // running mean |innovation| of the onsets
  double dead_unc_s = 0.0;         // half-width of the learnt window
};

// What a change can expect of its valves: the fastest and the slowest plausible.
struct SectionRampBounds {
  double total_lo_s = 0.0, total_hi_s = 0.0;  // command → end position
  double total_s = 0.0;                        // the estimates' mean
  double dead_lo_s = 0.0, dead_hi_s = 0.0;
};

class SectionTimingEstimator {
 public:
  // Throws std::invalid_argument naming the parameter.
  SectionTimingEstimator(const SectionTimingParams& params, int sections);

  // Every cycle: feedback() with the feedback read (before the supervisor judges overdue()),
  // command() with the sections commanded this cycle and that same feedback. observe() is both.
  void feedback(double t_s, SectionBits feedback) noexcept;
  void command(double t_s, SectionBits commanded, SectionBits feedback) noexcept;
  void observe(double t_s, SectionBits commanded, SectionBits feedback) noexcept;

  const ValveTiming& timing(int section, bool opening) const noexcept;
  // Over the sections in `changed`, moving toward open (opening) or closed.
  SectionRampBounds bounds(SectionBits changed, bool opening) const noexcept;
  // Expected time from the command to half travel: dead time + half the switching time.
  double half_travel_s(int section, bool opening) const noexcept;
  // The dead-time window a plan takes for this valve: told, or [0, min(dead_max_s, hi())], or
  // once learnt from the pressure (kDeadLearnAfter onsets) what those onsets bound. The upper end
  // narrows only where every onset came from a change of this valve alone (the pressure shows the
  // earliest of several valves).
  double dead_lo_s(int section, bool opening) const noexcept;
  double dead_hi_s(int section, bool opening) const noexcept;
  // During a one-way change, every cycle: since_command_s after the section command (what the
  // filtered pressure shows, its lag taken off), the share of the change's nozzles the pressure
  // shows moved with the return valve at its earliest (frac_early) and latest (frac_late)
  // plausible delay. The line through the shares in [kOnsetLo, kOnsetHi], extrapolated to 0, is
  // the ramp's onset. The fit ends once the share stays above kOnsetHi; a new command edge, a
  // poor fit or too few points drop it (no update).
  void pressure_onset(double since_command_s, double frac_early, double frac_late) noexcept;
  static constexpr double kOnsetLo = 0.1, kOnsetHi = 0.5;
  static constexpr int kOnsetMinPoints = 20, kOnsetConfirm = 10;
  static constexpr double kOnsetMaxRms = 0.05;  // fraction of the change: a noise-fooled fit is dropped
  static constexpr int kDeadLearnAfter = 1;
  SectionBits overdue() const noexcept { return overdue_; }
  SectionBits slowed() const noexcept { return slowed_; }           // maintenance warning
  SectionBits deadline_short() const noexcept { return short_; }    // configured deadline < measured
  int sections() const noexcept { return count_; }
  const SectionTimingParams& params() const noexcept { return p_; }
  // The told dead time of this valve (its own, else told_dead_s); < 0: not told.
  double told_dead_s(int section, bool opening) const noexcept;

 private:
  void measure(int section, bool opening, double sample_s, double t_s) noexcept;
  double deadline_s(int section, bool opening) const noexcept;
  double base_uncertainty(const ValveTiming& v) const noexcept;
  static constexpr double kMaxWearPerS = 0.05;
  static constexpr double kWearBlend = 0.7;
  ValveTiming& at(int section, bool opening) noexcept {
    return timing_[static_cast<std::size_t>(2 * section + (opening ? 1 : 0))];
  }

  SectionTimingParams p_;
  int count_;
  std::array<ValveTiming, 2 * kMaxTimedSections> timing_{};
  std::array<double, kMaxTimedSections> commanded_at_{};   // last command edge
  std::array<double, kMaxTimedSections> mismatch_since_{}; // NaN-free: valid while bit set
  SectionBits pending_ = 0;       // edge commanded, end not reached yet
  SectionBits travelling_ = 0;    // the mismatch began with a command edge
  SectionBits mismatch_ = 0;
  SectionBits last_cmd_ = 0;
  bool started_ = false;
  SectionBits overdue_ = 0, slowed_ = 0, short_ = 0;
  // Dead time from the pressure's onset: one least-squares line per return-valve end.
  struct LineFit {
    int n = 0, above = 0;
    double s = 0, f = 0, ss = 0, sf = 0, ff = 0;
    bool done = false;
    double onset_s = 0.0;
    void add(double x, double y) noexcept;
    bool onset(double& at_s) const noexcept;
  };
  void learn_dead(bool early_ok, double early_s, bool late_ok, double late_s) noexcept;
  SectionBits onset_mask_ = 0;     // the change being fitted (0: none)
  bool onset_opening_ = false;
  double onset_min_total_s_ = 0.0; // an onset after the fastest valve's end is not one
  LineFit fit_early_{}, fit_late_{};
};

}  // namespace spray::control
