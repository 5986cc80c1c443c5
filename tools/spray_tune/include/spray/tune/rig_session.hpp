#pragma once
// The tool's side of the rig: the daemon's own CAN path (RigIo over a can::CanBus, the DBC
// codecs, the [filters] chain) cycled at the config's loop rate, with a safety watch. On --sim
// the simulated rig (sim::SimWorld) shares an in-process virtual bus and the clock is simulated
// (no sleeping); on --can a SocketCAN interface and absolute CLOCK_MONOTONIC deadlines. The
// tool runs at normal priority: an experiment only needs its samples' true timestamps, which it
// records, not the daemon's 1 kHz jitter budget. Configuration time and experiment time are
// one thread; not RT-safe (records allocate).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "spray/can/dbc.hpp"
#include "spray/control/actuator_shaping.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/daemon/rig_io.hpp"
#include "spray/tune/record.hpp"

namespace spray::sim {
class SimWorld;
}

namespace spray::tune {

enum class AbortReason { None, NoPressure, PressureStale, PressureInvalid, OverPressure, ValveHeartbeatLost };
const char* to_string(AbortReason r) noexcept;

// What is watched, from the config: [supervisor] soft_limit_bar/soft_limit_ms on the filtered
// pressure, [can.pressure] stale_after_ms (a non-RT tool must not abort on a 5 ms scheduling
// hiccup, as the daemon's 5 ms supervisor deadline would), [supervisor]
// valve_heartbeat_timeout_ms, and [supervisor] startup_grace_ms for the first frames.
struct SafetyLimits {
  double soft_limit_bar = 6.5;
  int64_t soft_limit_ns = 20'000'000;
  int64_t pressure_stale_ns = 20'000'000;
  int64_t valve_heartbeat_ns = 350'000'000;
  int64_t startup_ns = 1'000'000'000;
};
SafetyLimits safety_limits(const daemon::RigConfig& cfg);

// Pure: judged once per cycle.
class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyLimits& limits) : lim_(limits) {}
  AbortReason check(int64_t now_ns, const daemon::RigInputs& in, bool have_pressure, double p_filt_bar) noexcept;
  const SafetyLimits& limits() const noexcept { return lim_; }

 private:
  SafetyLimits lim_;
  int64_t t0_ns_ = -1;
  int64_t over_since_ns_ = -1;
  int64_t invalid_since_ns_ = -1;
};

// Thrown after the valve has been released and the motor stopped.
class ExperimentAborted : public std::runtime_error {
 public:
  ExperimentAborted(AbortReason reason, double t_s, double p_filt_bar, const std::string& message)
      : std::runtime_error(message), reason_(reason), t_s_(t_s), p_filt_bar_(p_filt_bar) {}
  AbortReason reason() const noexcept { return reason_; }
  double t_s() const noexcept { return t_s_; }
  double p_filt_bar() const noexcept { return p_filt_bar_; }

 private:
  AbortReason reason_;
  double t_s_, p_filt_bar_;
};

// An experiment that ran safely but did not show what it needed (no motion, ...).
class ExperimentFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CycleSample {
  double t_s = 0.0;
  double command = 0.0;   // V or aperture %
  double valve_v = 0.0;   // sent to the valve node
  double p_raw_bar = 0.0;
  double p_filt_bar = 0.0;
  bool pressure_new = false;
  uint32_t sections_fb = 0;  // SectionFeedback: bit i = section i reads open
};

struct SessionStats {
  uint64_t cycles = 0;
  uint64_t overruns = 0;          // wall clock: deadlines missed (then skipped)
  double max_lateness_ms = 0.0;   // wall clock: worst wake-up after the deadline
};

class RigSession {
 public:
  // The simulated rig of the config's [sim] on an in-process virtual bus, simulated time
  // (wall_clock: on CLOCK_MONOTONIC deadlines instead, as on --can; for tests of that path).
  static std::unique_ptr<RigSession> simulated(const daemon::RigConfig& cfg, const can::DbcDatabase& db,
                                               bool wall_clock = false);
  // A SocketCAN interface, wall-clock time. The tool sends as `own_node` of the DBC (the
  // daemon's node): spray-rigd must not run on the same bus meanwhile.
  static std::unique_ptr<RigSession> socketcan(const daemon::RigConfig& cfg, const can::DbcDatabase& db,
                                               const std::string& interface, const std::string& own_node);
  ~RigSession();
  RigSession(const RigSession&) = delete;
  RigSession& operator=(const RigSession&) = delete;

  // One loop period: wait for the deadline, read the bus, check safety, send the command (Rig A:
  // volts, clamped to ±actuator.u_max_v; Rig B: aperture %, through the daemon's
  // time-proportioning shaper) and the sections. Appends to `rec` when given. Throws
  // ExperimentAborted after releasing the valve.
  const CycleSample& cycle(double command, Record* rec = nullptr);
  // The valve voltage directly (Rig B homing against its end stop).
  const CycleSample& cycle_volts(double volts, Record* rec = nullptr);
  // cycle(command) for `seconds`; returns the mean filtered pressure of the last 0.2 s.
  double hold(double seconds, double command, Record* rec = nullptr);
  // Valve released, motor stopped (0 V, output disabled) for `seconds`; no safety judgement.
  void release(double seconds) noexcept;

  bool aperture_actuator() const noexcept { return tp_.has_value(); }
  double dt_s() const noexcept { return dt_s_; }
  double now_s() const noexcept { return last_.t_s; }
  const CycleSample& last() const noexcept { return last_; }
  void reset_aperture_estimate(double pct) noexcept;
  double aperture_estimate() const noexcept;
  double u_max_v() const noexcept { return u_max_v_; }
  uint32_t sections_mask() const noexcept { return sections_mask_; }
  // The sections commanded open from the next cycle on (the section-valve experiment). A release
  // (and an abort) opens every configured section again: fewer open nozzles raise the pressure.
  void set_sections(uint32_t open_mask) noexcept { sections_mask_ = open_mask & all_sections_; }
  uint32_t configured_sections() const noexcept { return all_sections_; }
  const SessionStats& stats() const noexcept { return stats_; }
  const SafetyLimits& safety() const noexcept { return safety_.limits(); }
  bool is_simulated() const noexcept;
  // Simulated rig only (null on CAN): the world, and a script run before every cycle with the
  // simulated time (fault injection in tests: world.nodes().faults()).
  sim::SimWorld* world() noexcept;
  void set_script(std::function<void(double t_s, sim::SimWorld&)> script);

 private:
  struct Backend;
  RigSession(const daemon::RigConfig& cfg, const can::DbcDatabase& db, std::unique_ptr<Backend> backend);
  const CycleSample& run_cycle(double command, bool volts_direct, Record* rec);
  [[noreturn]] void abort(AbortReason reason);

  std::unique_ptr<Backend> b_;
  daemon::RigIo io_;
  control::PressureFilterChain filter_;
  std::optional<control::TimeProportioningShaper> tp_;
  SafetyMonitor safety_;
  double dt_s_;
  int64_t period_ns_;
  int64_t next_ns_ = 0, t0_ns_ = -1;
  double u_max_v_;
  uint32_t all_sections_;
  uint32_t sections_mask_;
  bool have_pressure_ = false;
  double p_raw_ = 0.0;
  CycleSample last_{};
  SessionStats stats_{};
};

}  // namespace spray::tune
