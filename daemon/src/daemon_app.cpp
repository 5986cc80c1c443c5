#include "spray/daemon/daemon_app.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <ctime>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/socketcan_bus.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/control_loop.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/cosimulation.hpp"
#include "spray/daemon/io_worker.hpp"
#include "spray/daemon/loop_runner.hpp"
#include "spray/daemon/process_stats.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/daemon/rig_io.hpp"
#ifndef SPRAY_LEAN_DAEMON
#include "spray/daemon/coverage_share_thread.hpp"
#include "spray/dds/dds_settings.hpp"
#include "spray/daemon/field_cosimulation.hpp"
#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"
#include "spray/record/job_record.hpp"
#include "spray/record/recorder.hpp"
#include "spray/record/writer_thread.hpp"
#endif
#include "spray/daemon/run_report.hpp"
#include "spray/daemon/systemd_notifier.hpp"
#include "spray/sim/scenario_toml.hpp"

#ifndef SPRAY_VERSION
#define SPRAY_VERSION "0.0.0"
#endif
#ifndef SPRAY_PLOT_SCRIPT
#define SPRAY_PLOT_SCRIPT ""
#endif

namespace spray::daemon {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

// --can with --scenario (HIL, tests/hil): the scenario plays the operator on the daemon's clock;
// the rig on the bus (spray-rig-sim) plays its speed profile.
class ScenarioOperatorHooks final : public CycleHooks {
 public:
  explicit ScenarioOperatorHooks(const sim::Scenario& s) : op_(s) {}
  void before_cycle(int64_t now_ns, ControlLoop& loop) noexcept override {
    if (t0_ns_ < 0) t0_ns_ = now_ns;
    op_.drive(static_cast<double>(now_ns - t0_ns_) * 1e-9, loop);
  }
  void after_cycle(int64_t, const ControlLoop&) noexcept override {}

 private:
  ScenarioOperator op_;
  int64_t t0_ns_ = -1;
};

}  // namespace



// Kernel receive filters: every message of the DBC that another node sends.
std::vector<can::MessageRef> own_messages(const can::DbcDatabase& db, const std::string& own) {
  std::vector<can::MessageRef> out;
  for (const auto& m : db.messages)
    if (m.transmitter == own) out.push_back(can::resolve_message(m));
  return out;
}

CommandLimits command_limits(const RigConfig& c, const ControllerBank& bank) {
  CommandLimits l{};
  l.target_rate_min_lpha = c.loop.limits.min_rate_lpha;
  l.target_rate_max_lpha = c.loop.limits.max_rate_lpha;
  l.nozzle_pressure_min_bar = c.loop.limits.min_manual_bar;
  l.nozzle_pressure_max_bar = c.loop.limits.max_manual_bar;
  l.pressure_hard_limit_bar = c.supervisor.hard_limit_bar;
  l.section_count = static_cast<unsigned>(c.loop.nozzles_per_section.size());
  l.controllers = bank.available_names();
  return l;
}

DaemonOutcome run_daemon(const DaemonOptions& o) {
  // --- configuration -------------------------------------------------------------------------
  ConfigDocument doc = ConfigDocument::load_file(o.config);
  for (const auto& s : o.sets) doc.apply_override(s);
  if (!o.controller.empty()) doc.apply_override("controller.active=\"" + o.controller + "\"");
  const RigConfig cfg = load_rig_config(doc);
  const can::DbcDatabase db = can::load_dbc_file(cfg.dbc_path);
  std::optional<sim::Scenario> scenario;
  if (!o.scenario.empty()) scenario = sim::load_scenario_file(o.scenario);
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  // field job: the whole job is loaded (maps projected, checked) before anything starts.
  std::optional<field::io::Job> job;
  if (!o.job.empty()) {
    if (!o.sim) throw std::invalid_argument("--job runs in the simulator: add --sim (on the vehicle spray-task reads the job)");
    if (scenario) throw std::invalid_argument("--job and --scenario: the job's route is the scenario");
    job = field::io::load_job(o.job, cfg.loop.setpoint);
    if (o.reverse_route) {  // two sprayers: the second starts where the route ends
      std::reverse(job->route.begin(), job->route.end());
      for (auto& leg : job->route) std::reverse(leg.points.begin(), leg.points.end());
    }
    for (const auto& w : job->warnings) spdlog::warn("{}", w.message);
    if (!job->nozzles_per_section.empty() && job->nozzles_per_section != cfg.loop.nozzles_per_section)
      throw std::invalid_argument(o.job + ": [boom] nozzles_per_section (" + std::to_string(job->nozzles_per_section.size()) +
                                  " sections) differs from the rig config's nozzles.per_section (" +
                                  std::to_string(cfg.loop.nozzles_per_section.size()) + " sections)");
    if (job->boom.section_widths_m.size() != cfg.loop.nozzles_per_section.size())
      throw std::invalid_argument(o.job + ": [boom] has " + std::to_string(job->boom.section_widths_m.size()) +
                                  " sections, the rig config " + std::to_string(cfg.loop.nozzles_per_section.size()));
  }

  // --record: the job record's tables are checked by the record library before anything runs.
  std::optional<record::JobInfo> record_job;
  if (!o.record_gpkg.empty()) {
    if (!job) throw std::invalid_argument("--record needs --sim --job FILE");
    record_job = record::load_job_file(o.job);
    if (record_job->rig_id.empty()) record_job->rig_id = job->rig_id.empty() ? cfg.dds.rig_id : job->rig_id;
  }
#else
  const std::optional<int> job;  // no field job in the vehicle daemon
#endif

  const bool replay = !o.replay.empty();
  const bool simulated_world = o.sim || replay;
  const std::string time_mode = !o.time_mode.empty() ? o.time_mode
                                : simulated_world    ? "simulated"
                                                     : "real";
  if (time_mode == "simulated" && !simulated_world)
    throw std::invalid_argument("--time simulated needs --sim or --replay (a real bus runs in real time)");
  if (cfg.loop.speed_truth != ControlLoopConfig::SpeedTruth::None && !o.sim)  // no truth on a vehicle
    throw std::invalid_argument((o.config.empty() ? std::string("the embedded default") : o.config) +
                                ": speed_fusion.diagnosis_truth: a simulator diagnosis; needs --sim (set it to \"none\")");
  double duration = o.duration_s;
  if (duration < 0) duration = scenario ? scenario->duration_s : 0.0;
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  if (job && o.duration_s < 0) duration = field_scenario(*job).duration_s;
#endif

  ControllerBank bank(cfg.controllers,
                      cfg.loop.actuator == ActuatorKind::TimeProportioning
                          ? control::OutputKind::AperturePercent
                          : control::OutputKind::MotorVoltage,
                      cfg.fuzzy_preload);
  if (o.check_config) {
    // Build what start-up builds from the config alone (the device codecs, the command limits),
    // so that a message or signal missing from the DBC fails here and not at start.
    can::VirtualCanBus check_hub;
    RigIo check_io(db, cfg.io, check_hub.endpoint("check"));
    if (cfg.dds.enabled) CommandValidator check_validator(command_limits(cfg, bank));
    std::printf("%s: OK (%s, rig %s, controller %s, dbc %s with %zu messages)\n",
                cfg.source.c_str(), cfg.identity.c_str(), cfg.rig_name.c_str(),
                cfg.controllers.active.c_str(), cfg.dbc_path.c_str(), db.messages.size());
    return {0, {}, {}};
  }

  // Before any thread exists: one malloc arena, small default thread stacks (rt_setup.hpp).
  for (const auto& w : prepare_process_memory(cfg.rt).warnings) spdlog::warn("memory: {}", w);

  // --- the bus and what is on it ------------------------------------------------------------
  const double dt_s = 1.0 / cfg.loop_rate_hz;
  std::unique_ptr<can::VirtualCanBus> hub;
  std::unique_ptr<can::CanBus> bus_owner;
  can::CanBus* bus = nullptr;
  std::unique_ptr<CycleHooks> hooks;
  SimCoSimulation* simulation = nullptr;
#ifndef SPRAY_LEAN_DAEMON
  FieldCoSimulation* field_sim = nullptr;  // field job
#endif
  ReplayBus* replay_bus = nullptr;
  std::unique_ptr<can::LogRecorder> recorder;
  int64_t t_start_ns = 0;
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  if (o.sim && job) {
    hub = std::make_unique<can::VirtualCanBus>(4096);
    bus = &hub->endpoint("spray-rigd");
    auto s = std::make_unique<FieldCoSimulation>(cfg.sim, db, *hub, *job, dt_s);
    if (o.sim_script) s->set_script(o.sim_script);
    field_sim = s.get();
    hooks = std::move(s);
  }
  // Two sprayers, one field: coverage shared on the DDS domain, by rig id and job.
  std::unique_ptr<CoverageShareThread> coverage_share;
  if (field_sim != nullptr && cfg.dds.enabled) {
    const std::string& crs = job->map.frame().crs;
    const auto colon = crs.find(':');
    const auto epsg = static_cast<uint32_t>(colon == std::string::npos ? 0 : std::atoi(crs.c_str() + colon + 1));
    coverage_share = std::make_unique<CoverageShareThread>(
        std::make_unique<CoverageShare>(cfg.dds.domain_id, cfg.dds.network_interface,
                                        cyclone_resource_xml(cfg.rt.thread_stack_bytes)),
        job->map.frame().origin_e, job->map.frame().origin_n, epsg);
    field_sim->set_coverage_share(&coverage_share->out(), &coverage_share->in(), cfg.dds.rig_id, o.lockstep_peers);
    coverage_share->start();
  } else if (o.lockstep_peers > 0) {
    throw std::invalid_argument("--lockstep-peers needs --sim --job and [dds] enabled = true");
  }
  if (field_sim != nullptr && !o.truth_out.empty()) field_sim->keep_true_track();
  // --record: the GeoPackage, resumed when it holds this job; the writer thread drains the queue.
  std::unique_ptr<record::GpkgStore> record_store;
  std::unique_ptr<record::Recorder> record_writer;
  std::unique_ptr<FieldCoSimulation::RecordQueue> record_queue;
  std::unique_ptr<FieldCoSimulation::RecordFaultQueue> record_fault_queue;
  nlohmann::json record_resumed;
  if (field_sim != nullptr && record_job) {
    const std::string& crs = job->map.frame().crs;  // "EPSG:326zz"
    const auto colon = crs.find(':');
    const int epsg = colon == std::string::npos ? 0 : std::atoi(crs.c_str() + colon + 1);
    if (epsg <= 0) throw std::invalid_argument(o.job + ": the field's frame has no EPSG code (" + crs + ")");
    record_store = std::make_unique<record::GpkgStore>(o.record_gpkg, record::Crs{epsg});
    const record::ResumeState rs = record::resume(*record_store, record_job->id, record_job->rig_id);
    double t0 = std::floor(static_cast<double>(std::time(nullptr)));
    if (rs.records > 0) {
      const std::size_t cells = field_sim->paint_resumed(rs.covered.polygons());
      t0 = std::max(t0, std::ceil(rs.t_end_s) + 1.0);  // after the last record: nothing overwritten
      spdlog::info("record: resuming job {} from {}: {} records, {:.4f} ha covered", record_job->id,
                   o.record_gpkg, rs.records, rs.covered.area_m2() / 1e4);
      record_resumed = {{"records", rs.records}, {"area_ha", rs.covered.area_m2() / 1e4},
                        {"t_end_s", rs.t_end_s}, {"cells_painted", cells}};
    }
    record_writer = std::make_unique<record::Recorder>(
        *record_store, field_sim->record_boom(control::make_nozzle_model(cfg.loop.setpoint.nozzle_size)),
        *record_job, 1.0, static_cast<int>(job->gnss.required));
    // Sized for the whole job up front: in simulated time the loop may outrun the writer.
    const double fixes = field_sim->duration_s() * job->gnss.sim_rate_hz;
    record_queue = std::make_unique<FieldCoSimulation::RecordQueue>(static_cast<std::size_t>(fixes) + 1024);
    field_sim->set_record_queue(record_queue.get(), t0, job->gnss.sim_noise_m <= 0.05 ? 4 : 2);
    record_fault_queue = std::make_unique<FieldCoSimulation::RecordFaultQueue>(1024);
    field_sim->set_record_fault_queue(record_fault_queue.get());
  }
#endif
  if (o.sim && job) {
    // the field job's hooks: above
  } else if (o.sim) {
    hub = std::make_unique<can::VirtualCanBus>(4096);
    bus = &hub->endpoint("spray-rigd");
    auto s = std::make_unique<SimCoSimulation>(cfg.sim, db, *hub, scenario ? &*scenario : nullptr,
                                               duration > 0 ? duration : 3600.0, dt_s);
    if (o.sim_script || o.stall_at_s >= 0) {
      auto script = o.sim_script;
      const double at = o.stall_at_s, span = o.stall_for_s;
      s->set_script([script, at, span, done = false](double t, sim::SimWorld& w) mutable {
        if (script) script(t, w);
        if (at >= 0 && !done && t >= at) {
          done = true;  // a hung loop thread, as far as everything else can tell
          std::this_thread::sleep_for(std::chrono::duration<double>(span));
        }
      });
    }
    simulation = s.get();
    hooks = std::move(s);
    if (!o.record_can.empty()) {
      const auto frames = static_cast<std::size_t>((duration > 0 ? duration : 60.0) * 2500.0) + 4096;
      recorder = std::make_unique<can::LogRecorder>(o.record_can, "vcan0", frames);
      hub->set_tap([r = recorder.get()](const can::CanFrame& f, std::string_view) { r->push(f); });
    }
  } else if (replay) {
    std::vector<can::CandumpEntry> entries;
    try {
      entries = can::CandumpReader::read_all(o.replay);
    } catch (const std::invalid_argument& e) {  // "candump line N: ...": say which file
      throw std::runtime_error(o.replay + ": " + e.what());
    }
    if (entries.empty()) throw std::runtime_error(o.replay + ": no frames in the log");
    auto rb = std::make_unique<ReplayBus>(std::move(entries), own_messages(db, o.own_node),
                                          static_cast<std::size_t>(4 * 1024 * 1024));
    replay_bus = rb.get();
    // Start on the recording's cycle grid so frames land in the cycles they were sent in.
    const int64_t period = static_cast<int64_t>(std::llround(1e9 / cfg.loop_rate_hz));
    t_start_ns = (replay_bus->first_timestamp_ns() / period) * period;
    hooks = std::make_unique<ReplayCoSimulation>(*replay_bus, scenario ? &*scenario : nullptr,
                                                 t_start_ns);
    bus_owner = std::move(rb);
    bus = bus_owner.get();
  } else {
    can::SocketCanConfig sc{};
    sc.interface = o.can.empty() ? cfg.can_interface : o.can;
    sc.filters = can::receive_filters(db, o.own_node);
    sc.rcvbuf_bytes = cfg.can_receive_buffer_kib * 1024;
    bus_owner = std::make_unique<can::SocketCanBus>(sc);
    bus = bus_owner.get();
    if (scenario) hooks = std::make_unique<ScenarioOperatorHooks>(*scenario);
  }

  // --- daemon parts --------------------------------------------------------------------------
  LoopChannels channels(time_mode == "simulated" ? 1u << 14 : 8192);
  Supervisor supervisor(cfg.supervisor);
  RigIo io(db, cfg.io, *bus);
  ControlLoop loop(cfg.loop, bank, supervisor, io, channels);
  loop.set_backpressure(time_mode == "simulated");

  std::unique_ptr<DdsBridge> dds;
  std::optional<CommandValidator> validator;
  if (cfg.dds.enabled) {
    DdsSettings ds = cfg.dds;
    ds.config_identity = cfg.identity;
    ds.version = SPRAY_VERSION;
    ds.thread_stack_bytes = cfg.rt.thread_stack_bytes;
    dds = std::make_unique<DdsBridge>(ds);
    validator.emplace(command_limits(cfg, bank));
  }
  SystemdNotifier notifier;
  IoWorkerConfig iw{};
  iw.telemetry_csv = o.telemetry_csv;
  iw.console_period_s = o.quiet ? 0.0 : (o.status_period_s >= 0 ? o.status_period_s : 1.0);
  if (time_mode == "real" && cfg.rt.enabled) iw.fifo_priority = cfg.io_fifo_priority;
  iw.stack_bytes = cfg.rt.thread_stack_bytes;
  iw.timed_commands_from_realtime = time_mode == "real";  // field job
  // Real time: one drain per telemetry sample, not a poll (drain_pacer.hpp).
  if (time_mode == "real")
    iw.drain_period_s = 1.0 / std::min(cfg.loop.telemetry_rate_hz, cfg.loop_rate_hz);
  IoWorker worker(channels, iw, dds.get(), validator ? &*validator : nullptr, &notifier);
  worker.start();

  RunnerConfig rc{};
  rc.period_ns = static_cast<int64_t>(std::llround(1e9 / cfg.loop_rate_hz));
  rc.duration_s = duration;
  rc.real_time = time_mode == "real" && cfg.rt.enabled;
  rc.rt = cfg.rt;
  rc.overrun = cfg.overrun;

  std::unique_ptr<Clock> clock;
  if (time_mode == "simulated")
    clock = std::make_unique<SimulatedClock>(t_start_ns);
  else
    clock = std::make_unique<MonotonicClock>();
  io.set_latency_clock(clock.get());

  spdlog::info("spray-rigd {}: {} ({}), controller {}, {} time, {}{}", SPRAY_VERSION,
               cfg.rig_name, cfg.identity, bank.active().name(), time_mode,
               o.sim ? "simulated rig on an in-process CAN bus"
                     : replay ? "replaying " + o.replay : "CAN " + (o.can.empty() ? cfg.can_interface : o.can),
               duration > 0 ? fmt::format(", {} s", duration) : std::string());

  std::atomic<bool>& stop = o.stop != nullptr ? *o.stop : g_stop;
  if (o.stop == nullptr) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
  }
  WatchdogFeeder watchdog(notifier, channels.loop_alive);
  // PM QoS for the whole process (rt_setup.hpp CpuLatencyRequest), held while the loop runs; a
  // missing or refused device is logged now, at start-up, and the daemon runs without it.
  CpuLatencyRequest pm_qos;
  if (rc.real_time) {
    std::vector<std::string> qos_warnings;
    pm_qos = CpuLatencyRequest(cfg.rt.cpu_dma_latency_us, cfg.rt.cpu_dma_latency_device,
                               qos_warnings);
    for (const auto& w : qos_warnings) spdlog::warn("rt: {}", w);
    if (pm_qos.held())
      spdlog::info("rt: holding {} = {} us while the loop runs", cfg.rt.cpu_dma_latency_device,
                   pm_qos.latency_us());
  }
  const CpuSample cpu0 = sample_process_cpu();
  const uint64_t io_wakeups0 = worker.wakeups();
  RunResult result{};
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  // --record: the writer, off the loop (SQLite never runs on the loop thread).
  std::optional<record::WriterThread> record_thread;
  if (record_writer)
    record_thread.emplace([&] {
      bool any = false;
      record::AsAppliedSample s;
      while (record_queue->try_dequeue(s)) {
        record_writer->consume(s);
        any = true;
      }
      // The supervisor's faults, into the job record's faults (job_faults).
      FieldCoSimulation::RecordFault f;
      while (record_fault_queue->try_dequeue(f)) {
        const std::string code(to_string(static_cast<FaultId>(f.fault)));
        record_store->write_fault(record_job->id, {f.t_s, f.raised ? code : code + "_cleared",
                                                   f.raised ? "supervisor: fault raised" : "supervisor: fault cleared"});
        any = true;
      }
      return any;
    });
#endif
  SizedThread loop_thread("spray-loop", cfg.rt.loop_stack_bytes, [&] {
    result = run_control_loop(*clock, loop, hooks.get(), rc, stop);
  });
  // READY once the loop thread is up and cycling.
  for (int i = 0; i < 2000 && channels.loop_alive.load() == 0 && !stop; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  notifier.ready();
  watchdog.start();
  loop_thread.join();
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  if (coverage_share)  // the others stop waiting for this rig
    coverage_share->finish(cfg.dds.rig_id, job->id, static_cast<double>(result.t_end_ns - result.t_start_ns) * 1e-9);
  nlohmann::json record_summary;
  if (record_thread) {
    if (const std::string error = record_thread->join(); !error.empty()) throw std::runtime_error("record: " + error);
    record_summary = record_writer->finish();
  }
#endif
  result.rt.cpu_dma_latency_us = pm_qos.latency_us();
  pm_qos = CpuLatencyRequest();  // released with the loop
  watchdog.stop();
  notifier.stopping();
  const CpuSample cpu1 = sample_process_cpu();
  const uint64_t io_wakeups = worker.wakeups() - io_wakeups0;
  result.sensor_to_command = io.sensor_to_command();
  if (result.rt_error) {
    worker.stop();
    spdlog::error("{}", result.rt_error_message);
    return {3, {}, {}};
  }
  if (!result.rt.warnings.empty())
    for (const auto& w : result.rt.warnings) spdlog::warn("rt: {}", w);

  // Final status: the motor is stopped and the sections are closed (run_control_loop did it).
  worker.stop();
  StatusSnapshot final_status{};
  if (auto s = worker.last_status()) final_status = *s;
  final_status.state = static_cast<uint8_t>(SupervisorState::Stopped);
  final_status.t_ns = result.t_end_ns;
  final_status.cycles = result.cycles;
  final_status.overruns = result.overruns;
  final_status.loop_heap_allocations = result.loop_heap_allocations;
  worker.publish_final_status(final_status);
  if (recorder) recorder->stop();

  // --- report ------------------------------------------------------------------------------
  RunDescription d{};
  d.controller = std::string(bank.active().name());
  d.scenario = scenario ? scenario->name : "";
  d.rig = cfg.rig_name;
  d.config_identity = cfg.identity;
  d.time_mode = time_mode;
  d.mode = o.sim ? "sim" : replay ? "replay" : "can";
  d.duration_s = static_cast<double>(result.t_end_ns - result.t_start_ns) * 1e-9;
  d.wall_s = static_cast<double>(cpu1.wall_ns - cpu0.wall_ns) * 1e-9;
  d.cpu_pct = cpu_percent(cpu0, cpu1);
  d.max_rss_kib = max_rss_kib();
  d.vm_lck_kib = proc_status_kib("VmLck");
  d.telemetry_dropped = loop.telemetry_dropped();
  std::optional<sim::MetricsReport> metrics;
  if (simulation != nullptr) {
    metrics = simulation->world().metrics().report();
    // Step figures belong to set-point steps; under rate control the set point follows the
    // speed continuously and every wiggle would count as a "step".
    if (!scenario || scenario->set_point != sim::SetPointSource::Pressure) metrics->steps.clear();
  }
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  if (field_sim != nullptr) {
    metrics = field_sim->world().metrics().report();
    metrics->steps.clear();
    d.scenario = "field-job " + job->id;
  }
#endif
  nlohmann::json report = make_run_report(d, result, metrics);
#ifndef SPRAY_LEAN_DAEMON  // field job: spray-rigd-field (spray-rigd execs it for --job)
  if (field_sim != nullptr) {  // field job
    report["field"] = field_sim->report(loop);
    if (!o.field_map.empty()) field_sim->write_map_json(o.field_map);
    if (coverage_share) {
      report["field"]["share"] = field_sim->share_report();
      report["field"]["share"]["dds_published"] = coverage_share->published();
      report["field"]["share"]["dds_received"] = coverage_share->received();
      report["field"]["share"]["dds_foreign_crs"] = coverage_share->foreign_crs();
      if (report["field"]["share"]["lockstep_timeouts"].get<uint64_t>() > 0)
        spdlog::warn("coverage share: lockstep given up: {} of {} peers seen, none progressed for 20 s of wall time",
                     report["field"]["share"]["peers"].get<std::size_t>(), o.lockstep_peers);
    }
    if (!o.truth_out.empty()) field_sim->write_truth_json(o.truth_out);
  }
  if (record_writer) {  // --record: the as-applied record and the job record it completed
    report["record"] = {{"gpkg", o.record_gpkg},
                        {"written", record_writer->written()},
                        {"dropped_samples", field_sim->record_dropped()},
                        {"resumed", record_resumed},
                        {"job_record", record_summary}};
  }
#endif
  if (const GainTrace& g = loop.gain_trace(); g.samples > 0)
    report["controller_gains"] = {{"samples", g.samples}, {"changes", g.changes},
                                  {"kp_min", g.kp_min}, {"kp_max", g.kp_max},
                                  {"ti_min_s", g.ti_min_s}, {"ti_max_s", g.ti_max_s},
                                  {"td_min_s", g.td_min_s}, {"td_max_s", g.td_max_s}};
  report["supervisor"] = {{"transitions", supervisor.transitions()}};
  // The io thread's wake-ups (it drains the loop's queues and publishes): what it costs on top
  // of the loop's own 1 per cycle.
  report["io_thread"] = {{"wakeups", io_wakeups},
                         {"wakeups_per_s", d.wall_s > 0 ? static_cast<double>(io_wakeups) / d.wall_s : 0.0},
                         {"drain_period_s", iw.drain_period_s}};
  report["speed"] = speed_json(loop, simulation);
  if (const ValveMonitorTrace& v = loop.valve_monitor_trace(); v.enabled) {
    // How close normal operation came to valve_not_responding: the longest run of cycles the
    // monitor said "not responding", against the deadline.
    const double ms_per_cycle = 1e3 / cfg.loop_rate_hz;
    report["supervisor"]["valve_monitor"] = {
        {"cycles", v.cycles},
        {"judged", v.judged},
        {"driven", v.driven},
        {"not_responding", v.not_responding},
        {"longest_not_responding_ms", static_cast<double>(v.longest_not_responding) * ms_per_cycle},
        {"deadline_ms", static_cast<double>(cfg.supervisor.valve_not_responding_ns) / 1e6},
        {"max_commanded_deg", v.max_commanded_deg}};
  }
  // Job totals, from measured quantities (control/job_totals.hpp).
  {
    const control::JobTotals& jt = loop.job_totals();
    report["job"] = {{"area_ha", jt.area_ha},
                     {"volume_l", jt.volume_l},
                     {"spraying_s", jt.spraying_s},
                     {"mean_rate_lpha", jt.area_ha > 0 ? jt.volume_l / jt.area_ha : 0.0}};
  }
  if (const control::SectionTimingEstimator* st = loop.section_timing()) {
    // Section valves' learnt timing (docs/section-valves.md), per section and direction.
    nlohmann::json secs = nlohmann::json::array();
    for (int i = 0; i < st->sections(); ++i) {
      nlohmann::json one = {{"section", i + 1},
                            {"slowed", ((st->slowed() >> i) & 1U) != 0U},
                            {"deadline_short", ((st->deadline_short() >> i) & 1U) != 0U}};
      for (const bool opening : {true, false}) {
        const control::ValveTiming& v = st->timing(i, opening);
        one[opening ? "open" : "close"] = {
            {"switches", v.switches}, {"total_s", v.total_s}, {"uncertainty_s", v.uncertainty_s},
            {"dead_s", v.dead_s}, {"switch_s", v.switch_s()}, {"first_total_s", v.first_total_s},
            {"last_sample_s", v.last_sample_s}, {"lead_s", loop.section_lead_s(i, opening)},
            // dead time from the pressure's onset: onsets fitted, the window the plans take
            {"dead_onsets", v.dead_switches}, {"dead_lo_s", st->dead_lo_s(i, opening)},
            {"dead_hi_s", st->dead_hi_s(i, opening)}, {"dead_unc_s", v.dead_unc_s},
            // the plausible range the plans take (a steady valve's lower end from the frame grid)
            {"lo_s", v.lo()}, {"hi_s", v.hi()}};
      }
      secs.push_back(one);
    }
    report["section_valves"] = {{"sections", secs},
                                {"lead_open_s", loop.section_lead_max_s(true)},
                                {"lead_close_s", loop.section_lead_max_s(false)}};
    if (const control::SectionChangeCompensator* c = loop.section_compensator()) {
      // The return valve's delay learnt from the pressure's onset (null: none yet), by direction.
      for (const bool raise : {false, true})
        report["section_valves"]["return_delay"][raise ? "raise" : "lower"] = {
            {"learnt_s", finite_or_null(c->learnt_delay_s(raise))},
            {"samples", c->learnt_delay_samples(raise)},
            {"identified_s", raise ? c->params().delay_raise_s : c->params().delay_lower_s}};
    }
    if (simulation != nullptr) {
      // The simulated valves, to set the learnt times against (before any drift).
      const sim::BoomLayout& b =
          cfg.sim.plant == sim::PlantKind::RigA ? cfg.sim.rig_a.boom : cfg.sim.rig_b.boom;
      const std::size_t n = b.nozzles_per_section.size();
      std::vector<double> open_s(n, b.section_switch_s), close_s(n, b.section_switch_s);
      if (b.section_open_s.size() == n) open_s = b.section_open_s;
      if (b.section_close_s.size() == n) close_s = b.section_close_s;
      report["section_valves"]["simulated"] = {{"open_s", open_s},
                                               {"close_s", close_s},
                                               {"dead_time_s", b.section_dead_time_s},
                                               {"drift_factor", b.section_drift_factor},
                                               {"drift_over_s", b.section_drift_over_s}};
    }
  }
  for (std::size_t i = 0; i < kFaultCount; ++i)
    report["supervisor"]["fault_counts"][std::string(to_string(static_cast<FaultId>(i)))] =
        supervisor.fault_counts()[i];
  report["can"] = {{"rx", bus->stats().rx_frames},
                   {"tx", bus->stats().tx_frames},
                   {"tx_dropped", bus->stats().tx_dropped},
                   {"decode_rejects", io.decode_rejects()},
                   {"unknown_frames", io.unknown_frames()},
                   {"rx_overflow", bus->stats().rx_overflow},
                   {"error_frames", bus->stats().error_frames},
                   {"error_passive", bus->stats().error_passive},
                   {"protocol_errors", bus->stats().protocol_errors},
                   {"bus_off", bus->stats().bus_off},
                   {"reopens", bus->stats().reopens}};
  if (replay_bus != nullptr) {
    report["replay"] = {{"log", o.replay},
                        {"frames_recorded_commands", replay_bus->recorded_commands().size()},
                        {"frames_sent", replay_bus->sent().size()}};
    if (!o.replay_commands.empty()) {
      can::CandumpWriter w(o.replay_commands, "replay");
      for (const auto& f : replay_bus->sent()) w.write(f);
      w.flush();
    }
  }
  // field job: the time-tagged commands the loop queued (a task controller's SECTIONS_AT /
  // TARGET_RATE_AT over DDS or the co-simulation's), how many came too late for their T and the
  // least time they had to spare (release − receipt).
  if (loop.timed_received() > 0)
    report["timed_commands"] = {{"received", loop.timed_received()},
                                {"late", loop.timed_late()},
                                {"pending", loop.timed_pending()},
                                {"min_margin_s", loop.timed_min_margin_s()}};
  if (!o.report.empty()) write_json_file(o.report, report);
  if (!o.wheel_calibration_out.empty()) {
    // Speed fusion: the "drive 100 m" calibration without the measured 100 m.
    const control::WheelCalibrationLearner& c = loop.wheel_calibration();
    if (!c.done()) {
      spdlog::error("--wheel-calibration-out: only {:.1f} m with both a wheel and a ground speed "
                    "(need {:.0f} m); nothing written",
                    c.ground_distance_m(), 100.0);
      return {1, {}, {}};
    }
    std::FILE* f = std::fopen(o.wheel_calibration_out.c_str(), "w");
    if (f == nullptr) {
      spdlog::error("{}: cannot write: {}", o.wheel_calibration_out, std::strerror(errno));
      return {1, {}, {}};
    }
    std::fprintf(f,
                 "# Learnt by spray-rigd from the %s speed: wheel %.2f m over ground %.2f m.\n"
                 "# Copy into the rig's config (or pass with --set). Hard ground: slip counts too.\n"
                 "[speed_fusion]\nwheel_calibration = %.5f\n",
                 control::to_string(loop.speed_fusion().state().ground_source),
                 c.wheel_distance_m(), c.ground_distance_m(), c.factor());
    std::fclose(f);
    spdlog::info("wheel calibration {:.5f} written to {}", c.factor(), o.wheel_calibration_out);
  }

  const double factor = d.wall_s > 0 ? d.duration_s / d.wall_s : 0.0;
  if (o.print_summary) {
  std::printf("spray-rigd: %s, %s, %.1f s of %s time in %.3f s wall (x%.1f), %llu cycles, "
              "%llu overruns, %llu loop allocations\n",
              d.controller.c_str(), d.scenario.empty() ? "no scenario" : d.scenario.c_str(),
              d.duration_s, time_mode.c_str(), d.wall_s, factor,
              static_cast<unsigned long long>(result.cycles),
              static_cast<unsigned long long>(result.overruns),
              static_cast<unsigned long long>(result.loop_heap_allocations));
  if (metrics) {
    const auto& m = *metrics;
    std::printf("  IAE %.3f bar·s, L2 %.4f bar", m.iae_bar_s, m.l2_bar);
    if (m.dose_error_pct) std::printf(", dose error %+.2f %%", *m.dose_error_pct);
    if (m.on_rate_distance_pct) std::printf(", on-rate distance %.1f %%", *m.on_rate_distance_pct);
    std::printf("\n");
    for (const auto& s : m.steps)
      std::printf("  step t=%5.1f s %5.2f -> %5.2f bar: settling %s, overshoot %.1f %%, "
                  "steady-state error %.2f %%\n",
                  s.t_start_s, s.from_bar, s.to_bar,
                  s.settling_time_s ? fmt::format("{:.3f} s", *s.settling_time_s).c_str() : "never",
                  s.overshoot_pct, s.steady_state_error_pct);
  }
  std::printf("  wake-up latency p50 %.1f us, p99 %.1f us, max %.1f us; CPU %.1f %%, max RSS %lld KiB\n",
              static_cast<double>(result.wake_latency.percentile_ns(0.5)) * 1e-3,
              static_cast<double>(result.wake_latency.percentile_ns(0.99)) * 1e-3,
              static_cast<double>(result.wake_latency.max_ns()) * 1e-3, d.cpu_pct,
              static_cast<long long>(d.max_rss_kib));
  std::printf("  job totals (measured): %.4f ha sprayed, %.2f L applied, %.1f s spraying\n",
              loop.job_totals().area_ha, loop.job_totals().volume_l, loop.job_totals().spraying_s);
  if (!o.report.empty()) std::printf("  report: %s\n", o.report.c_str());
  }

  if (!o.plot.empty()) {
    if (o.telemetry_csv.empty()) {
      spdlog::warn("--plot needs --telemetry-csv; no plot written");
    } else {
      std::string script = SPRAY_PLOT_SCRIPT;
      if (script.empty() || !std::filesystem::exists(script)) script = "tools/plot/plot_telemetry.py";
      const std::string cmd = "/usr/bin/python3 '" + script + "' '" + o.telemetry_csv + "' '" +
                              o.plot + "' --title '" + d.controller + " / " +
                              (d.scenario.empty() ? cfg.rig_name : d.scenario) + "'";
      if (std::system(cmd.c_str()) != 0) spdlog::warn("plot failed: {}", cmd);
    }
  }
  return {0, report, worker.events()};
}


}  // namespace spray::daemon
