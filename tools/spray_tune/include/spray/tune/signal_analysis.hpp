#pragma once
// Signal helpers shared by the Rig A and Rig B analyses. Pure functions on spans; they throw
// std::invalid_argument (naming what is wrong) on data they cannot judge.
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "spray/control/pressure_filters.hpp"

namespace spray::tune {

// The daemon's own filter chain ([filters]: pump notches + low-pass) run forward and then
// backward: the same attenuation of the pump pulsation, squared, and no phase lag, so a change
// is not delayed by the ~30 ms the causal chain adds (the analysis is offline). Starts each pass
// at rest on the end sample (no start-up transient).
std::vector<double> zero_phase_filter(std::span<const double> x, const control::PressureFilterParams& params);

struct RestStats {
  double mean = 0.0;
  double sigma = 0.0;  // standard deviation about the mean
  std::size_t n = 0;
};
// Samples with t0 <= t < t1. Throws when fewer than 10.
RestStats rest_stats(std::span<const double> t, std::span<const double> y, double t0, double t1);

// Least squares y = intercept + slope·t on indices [i0, i1).
struct LineFit {
  double slope = 0.0;
  double intercept = 0.0;
  double rms = 0.0;
  std::size_t n = 0;
  double at(double t) const noexcept { return intercept + slope * t; }
};
std::optional<LineFit> fit_line(std::span<const double> t, std::span<const double> y, std::size_t i0,
                                std::size_t i1);

struct OnsetParams {
  double rest_s = 0.5;           // baseline: the rest_s before t_cmd
  double sigma_factor = 6.0;     // detection threshold: this many σ of the baseline ...
  double min_threshold = 0.0;    // ... but at least this (signal units)
  // The departure is fitted between these levels above the baseline (signal units, in the
  // direction of motion); hi <= 0: up to the largest departure reached before t_fit_end.
  double fit_lo = 0.0;           // <= 0: the detection threshold
  double fit_hi = 0.0;
  // Or as fractions of the largest departure before t_fit_end_s (used when > 0): a pulse's
  // ramp is fitted on its middle, away from the corners the zero-phase filter rounds.
  double fit_lo_fraction = 0.0;
  double fit_hi_fraction = 0.0;
  double t_fit_end_s = 1e300;    // no sample at or after this enters the fit
  // Re-take the baseline over the rest_s that end baseline_gap_s before the departure (a slow
  // ramp: the valve rests in its dead zone for seconds after the command; noise wanders).
  bool baseline_before_departure = false;
  double baseline_gap_s = 0.1;
};

struct Onset {
  double baseline = 0.0, sigma = 0.0, threshold = 0.0;
  double t_detect_s = 0.0;   // first sample past the threshold
  double t_onset_s = 0.0;    // the fitted departure line meets the baseline
  double slope_per_s = 0.0;  // of the fitted line (signal units per second, signed)
  std::size_t fit_points = 0;
};

// Where y leaves its rest level after t_cmd in `direction` (+1 up, −1 down) on its way to the
// largest departure: that departure, fitted by a line between fit_lo and fit_hi, extrapolated
// back to the baseline. A robust threshold (k·σ, pump ripple and sensor noise) says *that* it
// moved; the line says *when*, without the detection lag a bare threshold has. nullopt: no
// departure past the threshold, or too few points to fit.
std::optional<Onset> find_onset(std::span<const double> t, std::span<const double> y, double t_cmd_s,
                                int direction, const OnsetParams& params);

double median(std::vector<double> v);  // NaN for an empty vector

}  // namespace spray::tune
