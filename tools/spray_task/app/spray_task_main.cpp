// spray-task: the field job in real time beside spray-rigd. GNSS from gpsd, Telemetry and
// Status from the daemon over DDS, the field planner (field/), section and target-rate commands
// sent the daemon's lead ahead of the moment they must take effect, and its own state on
// "spray_rig/TaskState" for the dashboard. Normal scheduling; no real-time priority.
// --record OUT.gpkg: the as-applied record of the job from what was measured, written by a thread
// of its own (record::Recorder) so that SQLite never delays the fixes; resumed on a restart.
// Exit codes: 0 stopped (signal or --duration), 1 start-up failure (job, DDS, record), 2 bad
// command line, 3 the record failed during the job.
#include <signal.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <thread>

#include <readerwriterqueue/readerwriterqueue.h>

#include "spray/daemon/coverage_conversion.hpp"
#include "spray/daemon/fault_ids.hpp"
#include "spray/dds/coverage_share.hpp"
#include "spray/dds/dds_client.hpp"
#include "spray/field/io/job_file.hpp"
#include "spray/field/io/map_loader.hpp"
#include "spray/gnss/gpsd_client.hpp"
#include "spray/record/field_sample.hpp"
#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"
#include "spray/record/job_record.hpp"
#include "spray/record/recorder.hpp"
#include "spray/record/writer_thread.hpp"
#include "spray/task/task_core.hpp"
#include "spray/task/task_dds.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

double realtime_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void copy_name(char* dst, std::size_t n, const std::string& s) {
  std::memset(dst, 0, n);
  std::memcpy(dst, s.data(), std::min(s.size(), n - 1));
}

spray::gnss::FixQuality required_quality(spray::field::io::FixQuality q) {
  using J = spray::field::io::FixQuality;
  using G = spray::gnss::FixQuality;
  switch (q) {
    case J::Gps: return G::kGps;
    case J::Dgps: return G::kDgps;
    case J::RtkFloat: return G::kRtkFloat;
    case J::RtkFixed: return G::kRtkFixed;
  }
  return G::kRtkFixed;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spray-task: the field job beside spray-rigd (gpsd + DDS; time-tagged section/rate commands)"};
  std::string job_path, gpsd = "localhost:2947", log_path, rig;
  uint32_t domain = 0;
  std::string iface;
  double lead_open = 0.30, lead_close = 0.30, lead_rate = 0.50, latency = 0.0, state_hz = 5.0, duration = 0.0;
  spray::gnss::MonitorConfig mc;
  bool manual = false, plain_commands = false;
  double dds_allowance = 0.05;
  std::string record_path, nozzle_size = "03";
  app.add_option("--job", job_path, "the job file (TOML)")->required();
  app.add_option("--gpsd", gpsd, "gpsd HOST:PORT")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--interface", iface, "network interface for DDS (default: CYCLONEDDS_URI)");
  app.add_option("--rig", rig, "rig id to command (default: the job's rig_id, else any rig)");
  app.add_option("--lead-open", lead_open, "s from a section request to the valve half open, until Status gives it")
      ->check(CLI::Range(0.0, 5.0))->capture_default_str();
  app.add_option("--lead-close", lead_close, "s from a section request to the valve half closed")
      ->check(CLI::Range(0.0, 5.0))->capture_default_str();
  app.add_option("--lead-rate", lead_rate, "s from a target-rate request to the pressure there")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  app.add_option("--gnss-latency", latency, "s from the fix's epoch to its arrival from gpsd")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--fix-timeout", mc.fix_timeout_s, "s without a fix that count as a lost fix")
      ->check(CLI::Range(0.05, 10.0))->capture_default_str();
  app.add_option("--warn-eph", mc.warn_eph_m, "m of eph above which a usable fix warns")
      ->check(CLI::Range(0.001, 100.0))->capture_default_str();
  app.add_flag("--plain-commands", plain_commands, "fallback: plain SECTIONS / TARGET_RATE sent at T − lead "
               "instead of SECTIONS_AT / TARGET_RATE_AT for T (a daemon without time-tagged commands)");
  app.add_option("--dds-allowance", dds_allowance, "s sent ahead of the daemon's Status lead, for the DDS latency "
                 "and this loop's poll (time-tagged commands)")->check(CLI::Range(0.0, 2.0))->capture_default_str();
  app.add_flag("--manual", manual, "start in manual mode: only the operator switches sections");
  app.add_option("--state-hz", state_hz, "TaskState publication rate")->check(CLI::Range(0.5, 20.0))->capture_default_str();
  app.add_option("--log", log_path, "append one JSON line per TaskState and per command sent to FILE");
  app.add_option("--duration", duration, "stop after this many seconds (0: until SIGINT/SIGTERM)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--record", record_path, "write the as-applied record and the job record into this GeoPackage "
                 "(resumes the job when it already holds it)");
  app.add_option("--nozzle", nozzle_size, "ISO nozzle size the daemon sprays with ([nozzles] iso_size), for the "
                 "record's applied rate")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const auto colon = gpsd.rfind(':');
  if (colon == std::string::npos) {
    fmt::print(stderr, "spray-task: --gpsd {}: HOST:PORT expected\n", gpsd);
    return 2;
  }
  std::unique_ptr<spray::field::io::Job> job;
  try {
    job = std::make_unique<spray::field::io::Job>(spray::field::io::load_job(job_path, spray::control::SetpointParams{}));
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-task: {}\n", e.what());
    return 1;
  }
  for (const auto& w : job->warnings) fmt::print(stderr, "spray-task: warning: {}\n", w.message);
  if (rig.empty()) rig = job->rig_id;
  mc.required = required_quality(job->gnss.required);
  mc.hold_distance_m = job->gnss.hold_distance_m;

  spray::task::TaskConfig tc;
  tc.gnss = mc;
  tc.leads.section_open_s = lead_open;
  tc.leads.section_close_s = lead_close;
  tc.leads.rate_s = lead_rate;
  tc.gnss_latency_s = latency;
  tc.timed = !plain_commands;
  tc.dds_allowance_s = dds_allowance;
  std::unique_ptr<spray::field::BoomFootprint> boom;
  std::unique_ptr<spray::task::TaskCore> core;
  std::unique_ptr<spray::field::io::FrameTransform> frame;
  std::unique_ptr<spray::daemon::DdsClient> client;
  std::unique_ptr<spray::task::TaskDds> tdds;
  std::unique_ptr<spray::daemon::CoverageShare> cshare;  // two sprayers, one field
  try {
    boom = std::make_unique<spray::field::BoomFootprint>(job->boom);
    core = std::make_unique<spray::task::TaskCore>(job->map, *boom, job->section_control, tc);
    frame = std::make_unique<spray::field::io::FrameTransform>(job->map.frame());
    spray::daemon::DdsClient::Options o;
    o.domain_id = domain;
    o.network_interface = iface;
    o.rig_id = rig;
    o.commands = true;
    client = std::make_unique<spray::daemon::DdsClient>(o);
    tdds = std::make_unique<spray::task::TaskDds>(domain, iface);
    cshare = std::make_unique<spray::daemon::CoverageShare>(domain, iface);
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-task: {}\n", e.what());
    return 1;
  }
  if (manual) core->set_mode(spray::field::SectionMode::Manual);
  spray::gnss::GpsdClient gps{{gpsd.substr(0, colon), gpsd.substr(colon + 1)}};

  std::ofstream log;
  if (!log_path.empty()) log.open(log_path, std::ios::app);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  fmt::print("spray-task: job {} ({} sections, {:.2f} ha sprayable), gpsd {}, DDS domain {}, rig '{}', {}\n", job->id,
             boom->sections(), core->snapshot().area_total_m2 / 1e4, gpsd, domain, rig,
             plain_commands ? "plain commands at T - lead" : fmt::format("time-tagged commands, {:.3f} s allowance", dds_allowance));
  std::fflush(stdout);

  // Two sprayers, one field: this rig's painted coverage out, the other rigs' of this job in.
  const std::string share_id = rig.empty() ? "spray-task" : rig;
  const auto& frame_def = job->map.frame();
  const auto epsg_colon = frame_def.crs.find(':');
  const auto epsg = static_cast<uint32_t>(epsg_colon == std::string::npos ? 0 : std::atoi(frame_def.crs.c_str() + epsg_colon + 1));
  // --record: checked (job tables, nozzle, CRS) and resumed before anything is sprayed.
  std::unique_ptr<spray::record::GpkgStore> record_store;
  std::unique_ptr<spray::record::Recorder> record_writer;
  double record_after_s = 0.0;  // samples up to the resumed record's end are not written again
  std::string record_job_id;
  if (!record_path.empty()) {
    try {
      spray::record::JobInfo rj = spray::record::load_job_file(job_path);
      if (rj.rig_id.empty()) rj.rig_id = share_id;
      if (epsg == 0) throw std::invalid_argument(job_path + ": the field's frame has no EPSG code (" + frame_def.crs + ")");
      if (job->nozzles_per_section.empty())
        throw std::invalid_argument(job_path + ": boom.nozzles_per_section: --record needs the nozzles of each section");
      std::vector<double> edges;
      for (int k = 0; k <= boom->sections(); ++k) edges.push_back(boom->edge_offset_m(k));
      auto rboom = spray::record::boom_from_edges(edges, job->boom.antenna_lateral_m, job->nozzles_per_section,
                                                  spray::control::make_nozzle_model(nozzle_size));
      record_store = std::make_unique<spray::record::GpkgStore>(record_path, spray::record::Crs{static_cast<int>(epsg)});
      const auto rs = spray::record::resume(*record_store, rj.id, rj.rig_id);
      if (rs.records > 0) {
        // The recorded ground counts as covered, so the planner keeps its sections shut over it.
        const double cell = core->coverage().cell_m();
        std::vector<spray::field::SwathQuad> quads;
        for (const auto& r : spray::record::cell_rows(rs.covered.polygons(), {frame_def.origin_e, frame_def.origin_n}, cell))
          quads.push_back({{r.x0, r.y - cell / 2}, {r.x0, r.y + cell / 2}, {r.x1, r.y - cell / 2}, {r.x1, r.y + cell / 2}});
        core->paint_peer(quads);
        record_after_s = rs.t_end_s;
        fmt::print("spray-task: record: resuming job {} from {}: {} records, {:.4f} ha covered\n", rj.id, record_path,
                   rs.records, rs.covered.area_m2() / 1e4);
      }
      record_job_id = rj.id;
      record_writer = std::make_unique<spray::record::Recorder>(*record_store, std::move(rboom), rj, 1.0,
                                                                static_cast<int>(job->gnss.required));
    } catch (const std::exception& e) {
      fmt::print(stderr, "spray-task: {}\n", e.what());
      return 1;
    }
  }
  // The writer thread: SQLite commits (synchronous=FULL) never hold up the fixes.
  moodycamel::ReaderWriterQueue<spray::record::AsAppliedSample> record_queue(1024);
  // The faults that occurred (the daemon's supervisor, the GNSS monitor), for job_faults.
  moodycamel::ReaderWriterQueue<spray::record::Fault> record_faults(64);
  std::optional<spray::record::WriterThread> record_thread;
  if (record_writer)
    record_thread.emplace([&] {
      bool any = false;
      spray::record::AsAppliedSample s;
      while (record_queue.try_dequeue(s)) {
        record_writer->consume(s);
        any = true;
      }
      spray::record::Fault f;
      while (record_faults.try_dequeue(f)) {
        record_store->write_fault(record_job_id, f);
        any = true;
      }
      return any;
    });
  // The latest Telemetry (measured pressure, speed, section feedback) for the record's samples.
  spray_rig_Telemetry last_telemetry{};
  double last_telemetry_at = -1e300;
  uint32_t last_active_faults = 0;
  std::optional<spray::record::MeasuredFix> last_sample;
  constexpr double kDeadReckonAfterS = 0.15;  // 1.5 periods of a 10 Hz receiver
  // One record sample: the position and heading given, the rest from the latest Telemetry.
  auto record_sample = [&](double t_s, spray::record::Point centre, double heading_cw, int quality) {
    if (t_s <= record_after_s) return;
    // Measured only: Telemetry older than 0.5 s (a silent daemon) records the sections as shut.
    const bool fresh = realtime_s() - last_telemetry_at <= 0.5;
    spray::record::MeasuredFix m;
    m.t_s = t_s;
    m.boom_centre = centre;
    m.heading_cw_rad = heading_cw;
    m.speed_mps = fresh ? last_telemetry.speed_mps : 0.0;
    m.pressure_bar = fresh ? last_telemetry.p_raw_bar : 0.0;
    m.target_rate_lpha = fresh ? last_telemetry.target_rate_lpha : 0.0;
    m.fix_quality = quality;
    m.section_feedback = fresh ? last_telemetry.sections_fb_mask : 0;
    record_queue.enqueue(spray::record::measured_sample(m));  // grows rather than drop (no real-time thread here)
    last_sample = m;
  };
  bool gnss_usable_seen = false;
  uint64_t coverage_seq = 0, peer_quads = 0;
  double next_coverage_beat = 0.0;
  std::vector<spray_rig_Coverage> coverage_in;
  auto publish_coverage = [&](spray::field::CoverageSegment seg) {
    spray_rig_Coverage d;
    std::size_t first = 0;
    do {
      spray::daemon::to_dds(seg, first, frame_def.origin_e, frame_def.origin_n, epsg, ++coverage_seq, d);
      cshare->publish(d);
      first += spray_rig_MAX_COVERAGE_QUADS;
    } while (first < seg.quads.size());
  };
  const double start = realtime_s();
  double next_state = start;
  uint32_t sequence = 0;
  bool warned_gpsd = false;
  // The daemon's own count of time-tagged commands it got too late for their T (Status).
  uint32_t daemon_timed_late = 0, daemon_timed_pending = 0;
  double daemon_section_lead = NAN;
  std::vector<spray_rig_Telemetry> telemetry;
  uint64_t last_fb = ~uint64_t{0};
  auto last_gnss = core->snapshot().gnss_state;
  auto boom_edges = std::vector<spray::field::Vec2>(static_cast<std::size_t>(boom->sections() + 1));
  while (!g_stop) {
    const auto fix = gps.poll(std::chrono::milliseconds(20));
    double now = realtime_s();
    if (duration > 0 && now - start >= duration) break;
    if (!gps.connected() && !warned_gpsd) {
      fmt::print(stderr, "spray-task: {} (retrying)\n", gps.last_error());
      warned_gpsd = true;
    } else if (gps.connected()) {
      warned_gpsd = false;
    }
    if (fix) {
      spray::field::Vec2 pos{};
      double heading = 0.0;
      if (fix->has_position()) {
        pos = frame->to_local(fix->lon_deg, fix->lat_deg);
        const double track = std::isfinite(fix->track_deg) ? fix->track_deg : core->snapshot().track_deg;
        heading = track * std::numbers::pi / 180.0 - frame->convergence_rad(fix->lon_deg, fix->lat_deg);
      }
      core->on_fix(now, *fix, pos, heading);
      if (record_writer && fix->has_position() && now - latency > record_after_s) {
        const spray::field::Vec2 c = boom->boom_centre(pos, heading);
        record_sample(now - latency, {c.x + frame_def.origin_e, c.y + frame_def.origin_n}, heading,
                      spray::gnss::gga_indicator(fix->quality));
      }
    }
    {
      auto quads = core->take_painted();
      if (!quads.empty() || now >= next_coverage_beat) {  // a heartbeat each second when idle
        publish_coverage({share_id, job->id, now, false, std::move(quads)});
        next_coverage_beat = now + 1.0;
      }
      coverage_in.clear();
      cshare->take(coverage_in);
      spray::field::CoverageSegment seg;
      for (const auto& c : coverage_in)
        if (spray::daemon::from_dds(c, frame_def.origin_e, frame_def.origin_n, epsg, seg) && seg.rig_id != share_id &&
            seg.job_id == job->id) {
          core->paint_peer(seg.quads);
          peer_quads += seg.quads.size();
        }
    }
    client->take_telemetry(telemetry);
    for (const auto& t : telemetry) {
      core->on_telemetry(static_cast<double>(t.t_ns) * 1e-9, t.speed_filt_mps, t.sections_fb_mask, t.applied_rate_lpha);
      if (log.is_open() && t.sections_fb_mask != last_fb)
        log << fmt::format(R"({{"event":"feedback","t":{:.3f},"fb_mask":{},"odometer_m":{:.3f}}})", realtime_s(),
                           t.sections_fb_mask, core->snapshot().odometer_m)
            << '\n';
      last_fb = t.sections_fb_mask;
    }
    if (record_writer && last_sample && realtime_s() - latency - last_sample->t_s > kDeadReckonAfterS) {
      // No fix: dead-reckoned from the last sample along its heading at the measured speed, so
      // the ground the sections still cover while the GNSS monitor holds is recorded (quality 0).
      const double t = realtime_s() - latency;
      const double d = last_sample->speed_mps * (t - last_sample->t_s);
      const double h = last_sample->heading_cw_rad;
      record_sample(t, {last_sample->boom_centre.x + d * std::sin(h), last_sample->boom_centre.y + d * std::cos(h)}, h, 0);
    }
    if (!telemetry.empty()) {
      last_telemetry = telemetry.back();
      last_telemetry_at = realtime_s();
      // The supervisor's faults as they are raised and cleared (as the co-simulation records them).
      const auto active = static_cast<uint32_t>(last_telemetry.active_faults);
      for (std::size_t k = 0; record_writer && k < spray::daemon::kFaultCount && k < 32; ++k) {
        const uint32_t bit = uint32_t{1} << k;
        if (((active ^ last_active_faults) & bit) == 0) continue;
        const std::string code(spray::daemon::to_string(static_cast<spray::daemon::FaultId>(k)));
        const bool raised = (active & bit) != 0;
        record_faults.enqueue({last_telemetry_at, raised ? code : code + "_cleared",
                               raised ? "supervisor: fault raised" : "supervisor: fault cleared"});
      }
      last_active_faults = active;
    }
    if (auto s = client->take_status()) {
      daemon_timed_late = s->timed_late;
      daemon_timed_pending = s->timed_pending;
      daemon_section_lead = s->timed_section_lead_s;
      core->on_operator_master(s->spray_on);
      // The daemon's own lead (valve timing + compensation + DDS budget) replaces the options'.
      auto lead = [](double v) { return std::isfinite(v) && v > 0.0 ? v : -1.0; };
      core->set_leads(lead(s->timed_section_lead_s), lead(s->timed_section_lead_s), lead(s->timed_rate_lead_s));
    }
    for (const auto& c : tdds->take_operator_commands("spray-task")) {
      if (c.kind == spray_rig_SECTIONS) core->on_operator_sections(c.sections_mask);
      if (c.kind == spray_rig_SPRAY) core->on_operator_master(c.value > 0.5);
    }
    now = realtime_s();
    const auto cmds = core->due(now);
    if (log.is_open() && core->snapshot().gnss_state != last_gnss)
      log << fmt::format(R"({{"event":"gnss","t":{:.3f},"gnss":"{}","reason":"{}","odometer_m":{:.3f},"hold_left_m":{:.3f}}})",
                         now, spray::gnss::gnss_state_name(core->snapshot().gnss_state),
                         spray::gnss::gnss_reason_name(core->snapshot().gnss_reason), core->snapshot().odometer_m,
                         core->snapshot().hold_left_m)
          << '\n';
    if (record_writer && core->snapshot().gnss_state != last_gnss) {
      // The GNSS monitor's faults: into holding or closed, and back out of them.
      using GS = spray::gnss::GnssState;
      const auto g = core->snapshot().gnss_state;
      const bool fault = g == GS::kHolding || g == GS::kClosed;
      const bool was_fault = last_gnss == GS::kHolding || last_gnss == GS::kClosed;
      if (gnss_usable_seen && (fault || was_fault))  // not the start's closed -> ok
        record_faults.enqueue({now, "gnss_" + std::string(spray::gnss::gnss_state_name(g)),
                               "GNSS monitor: " + std::string(spray::gnss::gnss_reason_name(core->snapshot().gnss_reason))});
      gnss_usable_seen = gnss_usable_seen || !fault;
    }
    last_gnss = core->snapshot().gnss_state;
    for (const auto& c : cmds) {
      spray_rig_Command cmd{};
      copy_name(cmd.rig_id, sizeof cmd.rig_id, rig);
      copy_name(cmd.controller, sizeof cmd.controller, "spray-task");
      cmd.sequence_no = ++sequence;
      const bool sections = c.kind == spray::task::TaskCommand::Kind::Sections;
      if (sections) {
        cmd.kind = c.timed ? spray_rig_SECTIONS_AT : spray_rig_SECTIONS;
        cmd.sections_mask = c.mask;
      } else {
        cmd.kind = c.timed ? spray_rig_TARGET_RATE_AT : spray_rig_TARGET_RATE;
        cmd.value = c.rate_lpha;
      }
      if (c.timed) cmd.at_ns = spray::task::realtime_ns(c.at_t_s);  // T, CLOCK_REALTIME
      client->send_command(cmd);
      // late_s: after its release time; ahead_s: how long before T it went out.
      if (log.is_open())
        log << fmt::format(R"({{"event":"command","t":{:.3f},"kind":"{}","timed":{},"mask":{},"rate_lpha":{:.1f},"at":{:.3f},"late_s":{:.3f},"ahead_s":{:.3f},"odometer_m":{:.3f}}})",
                           now, sections ? "sections" : "rate", c.timed, c.mask, c.rate_lpha, c.at_t_s,
                           now - c.send_t_s, c.at_t_s - now, core->snapshot().odometer_m)
            << '\n';
    }
    if (now >= next_state) {
      next_state = now + 1.0 / state_hz;
      const auto& s = core->snapshot();
      spray_rig_TaskState st{};
      copy_name(st.rig_id, sizeof st.rig_id, rig);
      st.t_ns = static_cast<int64_t>(now * 1e9);
      copy_name(st.job_id, sizeof st.job_id, job->id);
      st.mode = s.shown_manual() ? 1 : 0;  // the dashboard's AUTO / MANUAL
      st.gnss_state = static_cast<uint8_t>(s.gnss_state);
      copy_name(st.gnss_reason, sizeof st.gnss_reason, std::string(spray::gnss::gnss_reason_name(s.gnss_reason)));
      st.fix_quality = static_cast<uint8_t>(s.quality);
      st.gnss_faults = s.gnss_faults;
      st.eph_m = s.eph_m;
      st.hold_left_m = s.hold_left_m;
      st.lat_deg = s.lat_deg;
      st.lon_deg = s.lon_deg;
      st.track_deg = s.track_deg;
      st.speed_mps = s.speed_mps;
      st.sections = static_cast<uint8_t>(boom->sections());
      st.sections_cmd_mask = s.cmd_mask;
      st.sections_fb_mask = s.fb_mask;
      if (s.have_position) {
        boom->edges(s.antenna, s.heading_rad, boom_edges);
        st.boom_edge_count = static_cast<uint8_t>(boom_edges.size());
        for (std::size_t k = 0; k < boom_edges.size(); ++k)
          frame->to_wgs84(boom_edges[k], st.boom_edge_lon[k], st.boom_edge_lat[k]);
      }
      st.target_rate_lpha = s.target_rate_lpha;
      st.area_total_ha = s.area_total_m2 / 1e4;
      st.area_done_ha = s.area_done_m2 / 1e4;
      st.volume_l = s.volume_l;
      st.commands_sent = s.commands_sent;
      tdds->publish(st);
      if (log.is_open())
        log << fmt::format(
                   R"({{"event":"state","t":{:.3f},"mode":"{}","gnss":"{}","reason":"{}","quality":"{}","faults":{},)"
                   R"("eph_m":{:.3f},"hold_left_m":{:.3f},"odometer_m":{:.3f},"x":{:.3f},"y":{:.3f},"cmd_mask":{},"fb_mask":{},)"
                   R"("operator_off":{},"rate_lpha":{:.1f},"area_done_ha":{:.4f},"area_total_ha":{:.4f},"volume_l":{:.3f},"commands":{},)"
                   R"("commands_timed":{},"daemon_timed_late":{},"daemon_timed_pending":{},"daemon_section_lead_s":{:.4f}}})",
                   now, s.shown_manual() ? "manual" : "auto",
                   spray::gnss::gnss_state_name(s.gnss_state), spray::gnss::gnss_reason_name(s.gnss_reason),
                   spray::gnss::fix_quality_name(s.quality), s.gnss_faults, std::isfinite(s.eph_m) ? s.eph_m : -1.0,
                   s.hold_left_m, s.odometer_m, s.antenna.x, s.antenna.y, s.cmd_mask, s.fb_mask, s.operator_off,
                   s.target_rate_lpha, st.area_done_ha, st.area_total_ha, s.volume_l, s.commands_sent,
                   s.commands_timed, daemon_timed_late, daemon_timed_pending,
                   std::isfinite(daemon_section_lead) ? daemon_section_lead : -1.0)
            << std::endl;
    }
  }
  publish_coverage({share_id, job->id, realtime_s(), true, {}});
  cshare->wait_for_acks(1.0);
  int rc = 0;
  if (record_thread) {  // the open interval, then the job record
    const std::string record_error = record_thread->join();
    try {
      if (!record_error.empty()) throw std::runtime_error(record_error);
      const auto jr = record_writer->finish();
      fmt::print("spray-task: record: {} records written to {}; job record {:.4f} ha, {:.2f} L\n",
                 record_writer->written(), record_path, jr.value("treated_area_ha", 0.0), jr.value("volume_l", 0.0));
    } catch (const std::exception& e) {
      fmt::print(stderr, "spray-task: record: {}\n", e.what());
      rc = 3;
    }
  }
  fmt::print("spray-task: stopped ({} commands sent, {} time-tagged, {} late at the daemon; {:.3f} ha covered, {:.1f} L, "
             "{} quads of other rigs' coverage)\n",
             core->snapshot().commands_sent, core->snapshot().commands_timed, daemon_timed_late, core->snapshot().area_done_m2 / 1e4, core->snapshot().volume_l, peer_quads);
  return rc;
}
