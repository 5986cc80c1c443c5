#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/socketcan_bus.hpp"
#include "spray/daemon/clock.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/cycle_scheduler.hpp"
#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/daemon/process_stats.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/daemon/rt_setup.hpp"
#include "spray/daemon/run_report.hpp"
#include "spray/rig_sim/rig_faults.hpp"
#include "spray/rig_sim/rig_sim.hpp"
#include "spray/sim/scenario_toml.hpp"

namespace spray::rigsim {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

nlohmann::json bus_json(const can::CanBusStats& s) {
  return {{"rx", s.rx_frames},           {"tx", s.tx_frames},
          {"tx_dropped", s.tx_dropped},  {"rx_overflow", s.rx_overflow},
          {"error_frames", s.error_frames}, {"bus_off", s.bus_off},
          {"reopens", s.reopens}};
}

}  // namespace

RigSimOutcome run_rig_sim(const RigSimOptions& o) {
  daemon::ConfigDocument doc = daemon::ConfigDocument::load_file(o.config);
  for (const auto& s : o.sets) doc.apply_override(s);
  const daemon::RigConfig cfg = daemon::load_rig_config(doc);
  const can::DbcDatabase db = can::load_dbc_file(cfg.dbc_path);
  std::optional<sim::Scenario> scenario;
  if (!o.scenario.empty()) scenario = sim::load_scenario_file(o.scenario);
  double duration = o.duration_s;
  if (duration < 0) duration = scenario ? scenario->duration_s : 0.0;
  if (!std::isfinite(duration)) throw std::invalid_argument("--duration must be finite");
  const double dt_s = 1.0 / cfg.loop_rate_hz;  // the rig steps at the daemon's loop rate
  const auto period_ns = static_cast<int64_t>(std::llround(1e9 / cfg.loop_rate_hz));

  std::vector<RigFaultSpec> fault_specs;  // bad --fault is an error before the bus is opened
  for (const auto& f : o.faults) fault_specs.push_back(parse_rig_fault(f));

  can::SocketCanConfig sc{};
  sc.interface = o.can.empty() ? cfg.can_interface : o.can;
  sc.filters = daemon_filters(db, o.daemon_node);
  sc.rcvbuf_bytes = cfg.can_receive_buffer_kib * 1024;
  can::SocketCanBus bus(sc);
  FaultBus fault_bus(bus, db);
  RigFaultSchedule faults(std::move(fault_specs));
  RigSimCore core(cfg.sim, db, cfg.io.status, fault_bus, scenario ? &*scenario : nullptr,
                  duration > 0 ? duration : 3600.0, dt_s);

  std::atomic<bool>& stop = o.stop != nullptr ? *o.stop : g_stop;
  if (o.stop == nullptr) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
  }

  // Below the daemon under test by default: on one CPU (the VM) the controller must win.
  daemon::RtSettings rt = cfg.rt;
  rt.enabled = o.realtime;
  rt.priority = o.priority > 0 ? o.priority : (cfg.rt.priority > 1 ? cfg.rt.priority - 1 : 1);
  rt.allow_non_rt = true;  // "if permitted": a simulator runs without privileges too
  daemon::RtReport rt_report{};
  if (rt.enabled) rt_report = daemon::apply_realtime_setup(rt);
  for (const auto& w : rt_report.warnings) spdlog::warn("rt: {}", w);

  spdlog::info("spray-rig-sim: {} on {}, {}, {} Hz{}", cfg.rig_name, sc.interface,
               scenario ? "scenario " + scenario->name : std::string("no scenario"),
               cfg.loop_rate_hz, duration > 0 ? fmt::format(", {} s", duration) : std::string());

  // The plant is physics: missed deadlines are caught up back to back, so that simulated time
  // keeps pace with the wall clock (and with the daemon's) instead of falling behind.
  daemon::MonotonicClock clock;
  double waited_s = 0;
  if (o.wait_for_daemon_s > 0) {
    const int64_t w0 = clock.now_ns();
    const int64_t give_up = w0 + static_cast<int64_t>(o.wait_for_daemon_s * 1e9);
    std::array<can::CanFrame, 64> rx{};
    bool heard = false;
    // Only the daemon's ids pass the kernel filters; the frames read here are dropped (the next
    // valve command follows 1 ms later).
    for (int64_t t = w0; !heard && !stop.load(std::memory_order_relaxed); t += period_ns) {
      if (t > give_up)
        throw std::runtime_error(fmt::format("--wait-for-daemon: nothing from {} on {} in {} s",
                                             o.daemon_node, sc.interface, o.wait_for_daemon_s));
      clock.sleep_until(t);
      bus.service(t);
      const std::size_t n = bus.receive(rx);
      for (std::size_t i = 0; i < n; ++i) heard = heard || !rx[i].error;
    }
    waited_s = static_cast<double>(clock.now_ns() - w0) * 1e-9;
    spdlog::info("spray-rig-sim: daemon heard after {:.3f} s: scenario clock starts", waited_s);
  }
  daemon::OverrunPolicy policy{};
  policy.safe_after_streak = 0;
  policy.skip_missed = false;
  daemon::CycleScheduler sched(clock, period_ns, policy);
  const int64_t t0 = clock.now_ns();
  const int64_t end_ns = duration > 0 ? t0 + static_cast<int64_t>(std::llround(duration * 1e9))
                                      : INT64_MAX;
  sched.start(t0);
  const daemon::CpuSample cpu0 = daemon::sample_process_cpu();
  alloc::HeapAllocationCounter::track_this_thread();
  const uint64_t allocs0 = alloc::HeapAllocationCounter::loop_allocations();
  int64_t last = t0;
  while (!stop.load(std::memory_order_relaxed)) {
    const daemon::CycleTick tick = sched.wait_next();
    if (tick.deadline_ns > end_ns) break;
    if (!faults.empty())
      faults.apply(static_cast<double>(tick.deadline_ns - t0) * 1e-9,
                   core.world().nodes().faults(), fault_bus, bus);
    core.cycle(tick.deadline_ns);
    last = tick.deadline_ns;
    sched.end_cycle();
  }
  const uint64_t allocs = alloc::HeapAllocationCounter::loop_allocations() - allocs0;
  alloc::HeapAllocationCounter::untrack_this_thread();
  const daemon::CpuSample cpu1 = daemon::sample_process_cpu();

  const sim::MetricsReport m = core.world().metrics().report();
  const auto& ns = core.world().nodes().stats();
  const StatusTap& tap = core.tap();
  nlohmann::json r;
  r["tool"] = "spray-rig-sim";
  r["rig"] = cfg.rig_name;
  r["config"] = cfg.identity;
  r["interface"] = sc.interface;
  r["scenario"] = scenario ? scenario->name : "";
  r["duration_s"] = static_cast<double>(last - t0) * 1e-9;
  r["waited_for_daemon_s"] = waited_s;
  r["metrics_s"] = static_cast<double>(core.recorded()) * dt_s;
  r["control"] = daemon::control_json(m);
  r["loop"] = {{"cycles", sched.cycles()},
               {"late_cycles", sched.overruns()},
               {"max_late_streak", sched.max_overrun_streak()},
               {"wakeup_latency_us", daemon::latency_json(sched.wake_latency())},
               {"heap_allocations", allocs},
               {"cpu_pct", daemon::cpu_percent(cpu0, cpu1)}};
  r["rt"] = {{"requested", rt.enabled},   {"sched_fifo", rt_report.fifo},
             {"priority", rt_report.priority}, {"memory_locked", rt_report.memory_locked},
             {"warnings", rt_report.warnings}};
  r["can"] = bus_json(bus.stats());
  r["nodes"] = {{"frames_sent", ns.frames_sent},
                {"frames_dropped", ns.frames_dropped},
                {"valve_commands", ns.commands_received},
                {"valve_command_timeouts", ns.command_timeouts}};
  r["fault_transitions"] = faults.transitions();
  r["daemon_status"] = {
      {"frames", tap.status_frames()},
      {"rejects", tap.status_rejects()},
      {"first_s", tap.first_status_ns() != 0
                      ? nlohmann::json(static_cast<double>(tap.first_status_ns() - t0) * 1e-9)
                      : nlohmann::json(nullptr)}};
  if (!o.report.empty()) daemon::write_json_file(o.report, r);
  if (!o.quiet) {
    std::printf("spray-rig-sim: %.1f s, %llu cycles (%llu late, caught up), %llu daemon status "
                "frames, %llu valve commands\n",
                static_cast<double>(last - t0) * 1e-9,
                static_cast<unsigned long long>(sched.cycles()),
                static_cast<unsigned long long>(sched.overruns()),
                static_cast<unsigned long long>(tap.status_frames()),
                static_cast<unsigned long long>(ns.commands_received));
    std::printf("  IAE %.3f bar·s, L2 %.4f bar", m.iae_bar_s, m.l2_bar);
    if (m.dose_error_pct) std::printf(", dose error %+.2f %%", *m.dose_error_pct);
    if (m.on_rate_distance_pct) std::printf(", on-rate distance %.1f %%", *m.on_rate_distance_pct);
    std::printf("\n");
    if (!o.report.empty()) std::printf("  report: %s\n", o.report.c_str());
  }
  return {0, std::move(r)};
}

}  // namespace spray::rigsim
