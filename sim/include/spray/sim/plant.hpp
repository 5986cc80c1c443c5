#pragma once
// The one interface both simulated rigs implement. Pure and deterministic given a seed: no CAN,
// threads, clocks or I/O; time enters only as dt_s. step() does not allocate and never throws.
#include "spray/sim/boom.hpp"

namespace spray::sim {

enum class StepStatus {
  Ok,
  InvalidInput  // non-finite u or non-positive/non-finite dt: u treated as 0 V, bad dt ignored
};

class Plant {
 public:
  virtual ~Plant() = default;

  // Hold motor voltage u_v for dt_s and advance the plant (rig-specific sign, see each rig).
  virtual StepStatus step(double u_v, double dt_s) noexcept = 0;

  virtual double time_s() const noexcept = 0;
  // Noise-free pressure at the boom: the benchmark quantity.
  virtual double true_pressure_bar() const noexcept = 0;
  // What the transducer reports: true pressure + pump pulsation + sensor noise.
  virtual double measured_pressure_bar() const noexcept = 0;
  // Valve position: angle in degrees (Rig A) or aperture in % (Rig B).
  virtual double actuator_position() const noexcept = 0;

  // Open sections (bits beyond section_count() are ignored); takes effect at the next step().
  virtual void set_sections(SectionMask open) noexcept = 0;
  virtual SectionMask sections() const noexcept = 0;
  virtual int section_count() const noexcept = 0;
  virtual int open_nozzle_count() const noexcept = 0;
  // Flow of one open nozzle, and of all open nozzles, at the true pressure.
  virtual double nozzle_flow_lpm() const noexcept = 0;
  virtual double flow_lpm() const noexcept = 0;
  virtual const BoomLayout& boom() const noexcept = 0;
};

}  // namespace spray::sim
