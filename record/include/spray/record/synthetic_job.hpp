#pragma once
// A deterministic synthetic field job: straight parallel passes with U-turns on the headland,
// sections closed on the turns, a slowly varying measured pressure. Sample k is a pure function of
// k, so a restarted writer can pick up the same stream where its records end.
#include <cstdint>

#include "spray/record/as_applied.hpp"

namespace spray::record {

struct SyntheticJob {
  double t0_s = 1767261600.0;  // 2026-01-01T10:00:00Z
  double rate_hz = 10.0;
  double speed_mps = 2.8;
  double pass_length_m = 200.0;
  double origin_x = 500000.0, origin_y = 5800000.0;  // UTM metres
  double boom_width_m = 24.0;
  double pressure_bar = 3.0;  // mean; ±5 % wave so the applied rate varies
  double target_rate_lpha = 200.0;
  int sections = 24;
  // RTK drops to float (GGA quality 5) over [degraded_from_s, degraded_to_s) after t0.
  double degraded_from_s = 300.0, degraded_to_s = 306.0;

  double dt() const noexcept { return 1.0 / rate_hz; }
  double time(long k) const noexcept { return t0_s + static_cast<double>(k) / rate_hz; }
  // The first sample at or after t.
  long index_at(double t_s) const noexcept;
  AsAppliedSample sample(long k) const noexcept;
};

}  // namespace spray::record
