#pragma once
// Static-map feedforward for an aperture law: u_ff(p_set) is the aperture at which the valve's
// identified static map gives p_set (000 Table 2), so the PI only trims. This is the sprayer
// controllers' "anticipation" / pre-positioning (TeeJet, can-messages.md) and the usual
// companion of a gain schedule: the schedule handles the local gain, the map the bulk move.
// Built and validated at configuration time (allocates, throws); lookups are noexcept.
#include <vector>

namespace spray::control {

struct StaticMapFeedforwardParams {
  // Rows of the map, apertures strictly increasing, pressures strictly monotonic (either way).
  // Both empty = no feedforward.
  std::vector<double> aperture_pct;
  std::vector<double> pressure_bar;
};

class StaticMapFeedforward {
 public:
  // Throws std::invalid_argument ("feedforward_pressure_bar[2]: ...") for unequal lengths, a
  // single row, non-finite values, or rows that are not strictly monotonic.
  explicit StaticMapFeedforward(StaticMapFeedforwardParams params = {});

  bool enabled() const noexcept { return !a_.empty(); }
  // Inverse of the map by linear interpolation; pressures beyond the map give its end
  // apertures. NaN in (or disabled) → NaN.
  double aperture_pct(double p_bar) const noexcept;
  // The map itself: pressure at an aperture, linear between rows, held at the end rows.
  double pressure_bar(double aperture_pct) const noexcept;

 private:
  std::vector<double> a_, p_;  // sorted by increasing pressure
};

}  // namespace spray::control
