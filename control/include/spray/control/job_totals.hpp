#pragma once
// Job totals: area sprayed, volume applied and time spraying, integrated cycle by cycle from
// MEASURED quantities only: the transducer pressure through the nozzle model (rigs.md,
// q = q_ref·√(p/p_ref)), the measured ground speed and the section valves' feedback (the nozzles
// really open). Commands and set points never enter: a valve that does not follow its command,
// or a section that does not open, shows in the totals as it shows on the field. Pure, no
// allocation; the caller passes NaN for a quantity it does not have (stale, invalid).
#include "spray/control/nozzle_flow.hpp"

namespace spray::control {

struct JobTotalsConfig {
  NozzleModel nozzle{};
  double spacing_m = 0.5;          // width one nozzle covers
  // Below this pressure the nozzles' anti-drip diaphragm checks (typically 0.3–0.5 bar) keep them
  // shut: nothing is applied, whatever the model's √p says.
  double min_flow_pressure_bar = 0.3;
};

struct JobTotals {
  double area_ha = 0;       // ground covered by open nozzles while they flowed
  double volume_l = 0;      // liquid through the open nozzles
  double spraying_s = 0;    // time during which any open nozzle flowed
};

class JobTotalsCounter {
 public:
  explicit JobTotalsCounter(const JobTotalsConfig& config = {}) : cfg_(config) {}
  // One step of dt_s. pressure_bar / speed_mps: measured, NaN when not valid; open_nozzles from
  // the section feedback. Volume needs a pressure; area needs a speed as well; time needs flow.
  void step(double dt_s, double pressure_bar, double speed_mps, int open_nozzles) noexcept;
  const JobTotals& totals() const noexcept { return totals_; }
  void reset() noexcept { totals_ = {}; }

 private:
  JobTotalsConfig cfg_;
  JobTotals totals_{};
};

}  // namespace spray::control
