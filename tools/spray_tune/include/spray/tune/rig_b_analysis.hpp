#pragma once
// Rig B (000: time-proportioning valve): the reaction-curve experiment of 000 Table 2 (±10 %
// aperture steps at several operating points), a FOPDT per step by identify_fopdt, and 000
// Table 1's PI per band and direction, the band's model being the mean of its experiments
// (000 Table 3: "the mean of the different experiences in the corresponding operating point").
// Pure functions on records; throw std::invalid_argument on records they cannot use.
#include <span>
#include <utility>
#include <vector>

#include "spray/control/fopdt_identification.hpp"
#include "spray/control/pid.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/tune/record.hpp"

namespace spray::tune {

struct RigBAnalysisParams {
  control::PressureFilterParams filters{};  // the daemon's [filters], run zero-phase before the fit
  // The [filters] chain (run zero-phase) replaces identify_fopdt's own pre-filter. The tangent
  // is a secant over ±0.2 s (≈ 7 % of the ~2.8 s rise): the steepest part of a 10 % step is
  // the broad end of the valve's 2 s travel, where a 1 ms secant picks the residual ripple.
  control::FopdtIdentificationParams fopdt{control::FopdtMethod::TangentAnd63, 0.0, 0.1, 0.2};
  double min_change_bar = 0.1;  // smaller responses are refused (000 Table 2's "—")
  double detune = 1.0;  // Kp multiplier after Table 1 (000 detunes by hand; 1 = Table 1 as is)
};

struct ReactionStep {
  int direction = 0;           // +1 opening (aperture up, pressure down), −1 closing
  double aperture_from_pct = 0.0, aperture_to_pct = 0.0;
  double p_from_bar = 0.0, p_to_bar = 0.0;
  control::FopdtIdentification fit{};
  control::PidGains pi{};      // 000 Table 1 (PI row), %/bar
  double p_mid_bar() const noexcept { return 0.5 * (p_from_bar + p_to_bar); }
};
// The record holds the commanded aperture (a step at t_cmd_s) and the pressure.
ReactionStep analyze_reaction_step(const Segment& step, const RigBAnalysisParams& p);

// 000 Table 1, PI row, with the detuning factor on Kp.
control::PidGains table1_pi(const control::FopdtModel& m, double detune);
// Mean k, τ, t_r over the steps of one direction (0: both).
control::FopdtModel mean_model(std::span<const ReactionStep> steps, int direction);

struct BandTuning {
  int direction = 0;
  double p_from_bar = 0.0, p_to_bar = 0.0;
  control::FopdtModel model{};
  control::PidGains pi{};
  std::vector<std::size_t> steps;  // indices into the steps given
  bool borrowed = false;           // no step in the band: the nearest step's model
};
// One band per (p_from, p_to) of `bands` (the config's layout), each step assigned to the band
// holding its mid pressure (or, outside every band, the nearest band).
std::vector<BandTuning> tune_bands(std::span<const ReactionStep> steps, int direction,
                                   std::span<const std::pair<double, double>> bands, double detune);

}  // namespace spray::tune
