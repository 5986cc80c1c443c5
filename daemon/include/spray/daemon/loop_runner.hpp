#pragma once
// The loop thread: real-time setup, the absolute-deadline cycle, the optional co-simulation, and
// the stop conditions, in one place (after ros2_control_node). The same code runs on
// CLOCK_MONOTONIC at 1 kHz and in simulated time as fast as the CPU allows.
#include <atomic>
#include <cstdint>
#include <functional>

#include "spray/daemon/clock.hpp"
#include "spray/daemon/control_loop.hpp"
#include "spray/daemon/cycle_scheduler.hpp"
#include "spray/daemon/rt_setup.hpp"

namespace spray::daemon {

// Something stepped in the loop thread around each control cycle (the simulated rig, a replayed
// log). Must not allocate or block.
class CycleHooks {
 public:
  virtual ~CycleHooks() = default;
  virtual void before_cycle(int64_t now_ns, ControlLoop& loop) noexcept = 0;
  virtual void after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept = 0;
  virtual bool finished(int64_t now_ns) const noexcept { (void)now_ns; return false; }
};

struct RunnerConfig {
  int64_t period_ns = 1'000'000;
  double duration_s = 0.0;    // 0: until stopped
  bool real_time = false;     // apply RtSettings on the loop thread
  RtSettings rt{};
  OverrunPolicy overrun{};
};

struct RunResult {
  RtReport rt{};
  bool rt_error = false;
  std::string rt_error_message;
  uint64_t cycles = 0, overruns = 0, skipped = 0;
  uint32_t max_overrun_streak = 0;
  uint64_t loop_heap_allocations = 0;
  int64_t t_start_ns = 0, t_end_ns = 0;
  LatencyHistogram wake_latency{};
  LatencyHistogram work_time{};
  // Deepest point of the loop thread's stack (loop_stack_used_bytes); -1: not measured.
  int64_t stack_used_bytes = -1;
  // Pressure frame received -> valve command sent (RigIo::sensor_to_command), filled in by whoever
  // owns the RigIo (the runner does not see it).
  LatencyHistogram sensor_to_command{};
};

// Runs the loop on the calling thread until `stop`, the duration, or hooks->finished().
RunResult run_control_loop(Clock& clock, ControlLoop& loop, CycleHooks* hooks,
                           const RunnerConfig& config, std::atomic<bool>& stop);

}  // namespace spray::daemon
