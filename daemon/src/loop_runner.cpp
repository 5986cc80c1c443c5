#include "spray/daemon/loop_runner.hpp"

#include "spray/alloc/heap_allocation_counter.hpp"

namespace spray::daemon {

using alloc::HeapAllocationCounter;

RunResult run_control_loop(Clock& clock, ControlLoop& loop, CycleHooks* hooks,
                           const RunnerConfig& config, std::atomic<bool>& stop) {
  RunResult res{};
  if (config.real_time) {
    try {
      res.rt = apply_realtime_setup(config.rt);
    } catch (const RtSetupError& e) {
      res.rt_error = true;
      res.rt_error_message = e.what();
      return res;
    }
  }
  CycleScheduler sched(clock, config.period_ns, config.overrun);
  const int64_t t0 = clock.now_ns();
  const int64_t end_ns =
      config.duration_s > 0 ? t0 + static_cast<int64_t>(config.duration_s * 1e9) : INT64_MAX;
  sched.start(t0);
  res.t_start_ns = t0;

  // From here on the thread must not allocate: the counter proves it in the report.
  HeapAllocationCounter::track_this_thread();
  const uint64_t allocs_before = HeapAllocationCounter::loop_allocations();
  int64_t now = t0;
  while (!stop.load(std::memory_order_relaxed)) {
    const CycleTick tick = sched.wait_next();
    now = tick.deadline_ns > tick.woke_ns ? tick.deadline_ns : tick.woke_ns;
    if (now > end_ns || (hooks != nullptr && hooks->finished(now))) break;
    if (hooks != nullptr) hooks->before_cycle(tick.deadline_ns, loop);
    loop.set_loop_stats(sched, HeapAllocationCounter::loop_allocations() - allocs_before);
    CycleTick t = tick;
    if (clock.simulated()) t.woke_ns = tick.deadline_ns;
    loop.cycle(t, sched.overrun_streak());
    if (hooks != nullptr) hooks->after_cycle(tick.deadline_ns, loop);
    sched.end_cycle();
  }
  res.loop_heap_allocations = HeapAllocationCounter::loop_allocations() - allocs_before;
  HeapAllocationCounter::untrack_this_thread();
  res.stack_used_bytes = loop_stack_used_bytes(res.rt);
  loop.command_safe_stop(now);
  res.t_end_ns = now;
  res.cycles = sched.cycles();
  res.overruns = sched.overruns();
  res.skipped = sched.skipped();
  res.max_overrun_streak = sched.max_overrun_streak();
  res.wake_latency = sched.wake_latency();
  res.work_time = sched.work_time();
  return res;
}

}  // namespace spray::daemon
