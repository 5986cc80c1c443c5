#include "spray/control/job_totals.hpp"

#include <cmath>

namespace spray::control {

void JobTotalsCounter::step(double dt_s, double pressure_bar, double speed_mps,
                            int open_nozzles) noexcept {
  if (!(dt_s > 0) || open_nozzles <= 0 || !std::isfinite(pressure_bar) ||
      pressure_bar < cfg_.min_flow_pressure_bar)
    return;
  const double q_lpm = cfg_.nozzle.flow_lpm(pressure_bar) * open_nozzles;
  if (!(q_lpm > 0)) return;
  totals_.volume_l += q_lpm * dt_s / 60.0;
  totals_.spraying_s += dt_s;
  // Area only while moving forward at a known speed: a standing boom wets one strip, not a field.
  if (std::isfinite(speed_mps) && speed_mps > 0)
    totals_.area_ha += speed_mps * dt_s * cfg_.spacing_m * open_nozzles * 1e-4;
}

}  // namespace spray::control
