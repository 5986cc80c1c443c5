#pragma once
// Rig B's static map with hysteresis and its per-operating-point FOPDT parameters (000 Table 2).
// Hysteresis model (our choice, stated): a play operator between the two measured branches.
// Opening moves the pressure down along the opening branch, closing moves it up along the
// closing branch; on a reversal the pressure holds until the other branch is reached. This keeps
// the map monotonic in each direction (switching branches outright would make a closing step
// first *drop* the pressure, since the closing branch lies below the opening one).
// Built at configuration time; all queries are allocation-free.
#include <vector>

#include "spray/sim/rig_b_params.hpp"

namespace spray::sim {

class RigBValveMap {
 public:
  // Sorts each branch by aperture and fills the "—" cells. Throws std::invalid_argument.
  explicit RigBValveMap(const RigBParams& p);

  // Static branch pressures at an aperture (linear interpolation, constant beyond the rows).
  double opening_bar(double aperture_pct) const noexcept;
  double closing_bar(double aperture_pct) const noexcept;
  // One play-operator update: the static pressure after moving to aperture_pct, from p_prev_bar.
  double hysteresis_bar(double p_prev_bar, double aperture_pct, bool opening) const noexcept;

  // FOPDT delay and time constant at an operating point on a branch (interpolated, 000 Table 2).
  double delay_s(double aperture_pct, bool opening) const noexcept;
  double tau_s(double aperture_pct, bool opening) const noexcept;

  const std::vector<RigBTableRow>& opening_rows() const noexcept { return opening_; }
  const std::vector<RigBTableRow>& closing_rows() const noexcept { return closing_; }

 private:
  std::vector<RigBTableRow> opening_;
  std::vector<RigBTableRow> closing_;
};

}  // namespace spray::sim
