#pragma once
// What an experiment recorded: one sample per control cycle, as the tool saw it on the bus.
// Analysis functions take these (or synthetic ones in the unit tests); nothing here talks to a
// rig. Configuration-time code: allocates freely.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace spray::tune {

struct Record {
  std::vector<double> t_s;         // cycle time since the session started
  std::vector<double> command;     // what the experiment asked: V (Rig A) or aperture % (Rig B)
  std::vector<double> valve_v;     // the voltage sent to the valve node this cycle
  std::vector<double> p_raw_bar;   // latest transducer sample (held when none arrived)
  std::vector<double> p_filt_bar;  // the daemon's causal filter chain ([filters])

  void push(double t, double cmd, double v, double p_raw, double p_filt);
  std::size_t size() const noexcept { return t_s.size(); }
  bool empty() const noexcept { return t_s.empty(); }
  // First index with t_s >= t (size() when none).
  std::size_t index_at(double t) const noexcept;
  // The samples with t0 <= t_s < t1.
  Record slice(double t0, double t1) const;
};

// One experiment on a record: a command change at t_cmd_s (and back at t_end_s for a pulse or a
// ramp's stop), in `direction` (+1: raises the pressure on Rig A / opens the valve on Rig B).
struct Segment {
  std::string kind;        // "ramp", "pulse", "step", "reaction"
  int direction = 0;
  double t_cmd_s = 0.0;    // the command changed in the cycle at this time
  double t_end_s = 0.0;    // the command went back to rest (pulse, ramp); = end of record for a step
  double amplitude = 0.0;  // |u| of a pulse/step (V), ramp rate (V/s), or aperture step (%)
  double from = 0.0;       // Rig B: aperture before / after
  double to = 0.0;
  Record rec;              // starts at rest, before t_cmd_s
};

}  // namespace spray::tune
