// spray-record: writes as-applied records to a GeoPackage from a sample stream, off the loop.
// The "loop" thread here is a deterministic synthetic field job (SyntheticJob) paced in (scaled)
// real time; it hands samples to the writer thread through a lock-free SPSC queue, as the daemon's
// loop hands telemetry out (loop_channels.hpp). The writer aggregates 1 s intervals and commits each
// interval in one transaction.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <readerwriterqueue/readerwriterqueue.h>
#include <sys/resource.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "spray/record/geopackage.hpp"
#include "spray/record/isoxml.hpp"
#include "spray/record/job_file.hpp"
#include "spray/record/job_record.hpp"
#include "spray/record/recorder.hpp"
#include "spray/record/synthetic_job.hpp"

using namespace spray::record;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct RunOptions {
  std::string job_file, gpkg, record_json;
  int epsg = 32631;
  int sections = 24;
  double duration_s = 600.0;
  double speedup = 1.0;  // 0: as fast as the writer goes (benchmark)
  double interval_s = 1.0;
  double replay_s = 0.0;  // restart this far before the last record (coverage must stop re-spraying)
  double boom_width_m = 24.0;
  int nozzles_per_section = 2;
  bool progress = false;
  bool no_drop = false;  // wait for room in the queue instead of dropping (tests that compare runs)
};

BoomGeometry boom_for(const SyntheticJob& sj, int per_section) {
  return regular_boom(sj.sections, per_section, sj.boom_width_m / (sj.sections * per_section),
                      spray::control::make_nozzle_model("03"));
}

int run(const RunOptions& o) {
  JobInfo job = load_job_file(o.job_file);  // refused here, before anything is sprayed
  if (job.rig_id.empty()) job.rig_id = "rig-a-01";
  SyntheticJob sj;
  sj.sections = o.sections;
  sj.boom_width_m = o.boom_width_m;
  sj.target_rate_lpha = job.target_rate_lpha;
  const BoomGeometry boom = boom_for(sj, o.nozzles_per_section);
  // The stream's pressure gives the job's rate at its speed (then waves ±5 % around it).
  const double spacing = boom.sections[0].width_m / boom.sections[0].nozzles;
  sj.pressure_bar = boom.nozzle.pressure_bar(spray::control::flow_lpm_for_rate(sj.target_rate_lpha, sj.speed_mps, spacing));

  GpkgStore store(o.gpkg, Crs{o.epsg});
  const ResumeState rs = resume(store, job.id, job.rig_id);
  const long k_end = sj.index_at(sj.t0_s + o.duration_s);
  long k0 = 0;
  if (rs.t_end_s > 0.0) k0 = std::max(0L, sj.index_at(rs.t_end_s - o.replay_s));
  if (o.progress) setvbuf(stdout, nullptr, _IOLBF, 0);  // a line survives a SIGKILL once printed
  if (o.progress) std::printf("resume %.3f %ld %ld\n", rs.t_end_s, rs.records, k0);
  std::fflush(stdout);

  moodycamel::ReaderWriterQueue<AsAppliedSample> queue(1024);
  std::atomic<bool> done{false};
  std::atomic<long> dropped{0};
  std::atomic<long> masked_steps{0};

  // The loop side: no allocation, no I/O; try_enqueue on the preallocated queue.
  std::thread feeder([&] {
    const auto wall0 = std::chrono::steady_clock::now();
    for (long k = k0; k <= k_end; ++k) {
      AsAppliedSample s = sj.sample(k);
      // Section control on restart: a section over recorded ground stays shut. The test point is
      // the middle of the ground the section covers in the next step.
      if (!rs.covered.empty() && s.section_open != 0) {
        const AsAppliedSample next = sj.sample(k + 1);
        for (int i = 0; i < sj.sections; ++i) {
          if (!((s.section_open >> i) & 1U)) continue;
          const double lat = boom.sections[static_cast<std::size_t>(i)].lateral_m;
          const double mx = 0.5 * (s.x + next.x - (std::sin(s.heading_rad) + std::sin(next.heading_rad)) * lat);
          const double my = 0.5 * (s.y + next.y + (std::cos(s.heading_rad) + std::cos(next.heading_rad)) * lat);
          if (rs.covered.contains({mx, my})) {
            s.section_open &= ~(std::uint64_t{1} << i);
            masked_steps.fetch_add(1, std::memory_order_relaxed);
          }
        }
      }
      if (o.speedup > 0.0) {
        std::this_thread::sleep_until(wall0 + std::chrono::duration<double>(static_cast<double>(k - k0) * sj.dt() / o.speedup));
      }
      if (o.speedup > 0.0 && !o.no_drop) {
        if (!queue.try_enqueue(s)) dropped.fetch_add(1, std::memory_order_relaxed);
      } else {
        while (!queue.try_enqueue(s)) std::this_thread::yield();
      }
    }
    done.store(true, std::memory_order_release);
  });

  Recorder rec_writer(store, boom, job, o.interval_s);
  const double cpu0 = thread_cpu_s();
  const auto wall0 = std::chrono::steady_clock::now();
  AsAppliedSample s;
  for (;;) {
    if (!queue.try_dequeue(s)) {
      if (done.load(std::memory_order_acquire) && queue.size_approx() == 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    rec_writer.consume(s);
    if (o.progress) std::printf("t %.3f\n", s.t_s);
  }
  feeder.join();
  const double writer_cpu = thread_cpu_s() - cpu0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const double finish_cpu0 = thread_cpu_s();
  const nlohmann::json rec = rec_writer.finish();  // end of job: last interval, union of the polygons, job record
  const double finish_cpu = thread_cpu_s() - finish_cpu0;
  if (!o.record_json.empty()) std::ofstream(o.record_json) << rec.dump(2) << "\n";
  const double stream_s = static_cast<double>(k_end - k0) * sj.dt();
  nlohmann::json stats{{"records_written", rec_writer.written()},
                       {"records_total", rec["records"]},
                       {"sections", o.sections},
                       {"stream_s", stream_s},
                       {"wall_s", wall},
                       {"records_per_s_wall", wall > 0 ? static_cast<double>(rec_writer.written()) / wall : 0.0},
                       {"writer_cpu_s", writer_cpu},
                       {"writer_cpu_pct_of_stream", stream_s > 0 ? 100.0 * writer_cpu / stream_s : 0.0},
                       {"finish_job_cpu_s", finish_cpu},
                       {"dropped_samples", dropped.load()},
                       {"masked_section_steps", masked_steps.load()},
                       {"treated_area_ha", rec["treated_area_ha"]},
                       {"volume_l", rec["volume_l"]}};
  std::printf("stats %s\n", stats.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spray-record: as-applied GeoPackage, job record and ISOXML export"};
  app.require_subcommand(1);
  RunOptions o;
  auto* run_cmd = app.add_subcommand("run", "record a synthetic field job (resumes a job already in the file)");
  run_cmd->add_option("--job", o.job_file, "job file (TOML: [job], [product], [crop])")->required();
  run_cmd->add_option("--gpkg", o.gpkg, "GeoPackage to write")->required();
  run_cmd->add_option("--record-json", o.record_json, "write the job record as JSON here");
  run_cmd->add_option("--epsg", o.epsg, "projected CRS of the positions");
  run_cmd->add_option("--sections", o.sections, "boom sections (1..64)")->check(CLI::Range(1, 64));
  run_cmd->add_option("--boom-width", o.boom_width_m, "boom width [m]");
  run_cmd->add_option("--nozzles-per-section", o.nozzles_per_section, "nozzles per section")->check(CLI::Range(1, 64));
  run_cmd->add_option("--duration", o.duration_s, "job length [s of stream time]");
  run_cmd->add_option("--speedup", o.speedup, "stream time per wall time (0: unpaced benchmark)");
  run_cmd->add_option("--interval", o.interval_s, "record interval [s]");
  run_cmd->add_option("--replay", o.replay_s, "on restart, replay this many seconds before the last record");
  run_cmd->add_flag("--no-drop", o.no_drop, "wait when the queue is full instead of dropping the sample");
  run_cmd->add_flag("--progress", o.progress, "print each consumed sample time (for the crash test)");

  std::string check_file;
  auto* check_cmd = app.add_subcommand("check-job", "validate a job file's [job], [product], [crop]");
  check_cmd->add_option("file", check_file)->required();

  std::string ex_job, ex_gpkg, ex_dir;
  int ex_epsg = 32631;
  auto* export_cmd = app.add_subcommand("export-isoxml", "write TASKDATA/TASKDATA.XML + TLG00001 time log of a job");
  export_cmd->add_option("--job", ex_job, "job file")->required();
  export_cmd->add_option("--gpkg", ex_gpkg, "GeoPackage with the job's records")->required();
  export_cmd->add_option("--out", ex_dir, "directory to hold TASKDATA/")->required();
  export_cmd->add_option("--epsg", ex_epsg, "projected CRS of the GeoPackage");

  std::string im_file, im_task;
  auto* import_cmd = app.add_subcommand("import-zones", "print the treatment zones of an ISOXML task as GeoJSON");
  import_cmd->add_option("file", im_file, "TASKDATA.XML")->required();
  import_cmd->add_option("--task", im_task, "task designator (default: the first task)");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run_cmd) return run(o);
    if (*check_cmd) {
      const JobInfo j = load_job_file(check_file);
      std::printf("%s: job %s, product %s (%s), crop %s: ok\n", check_file.c_str(), j.id.c_str(),
                  j.product.name.c_str(), j.product.authorisation_number.c_str(), j.crop.eppo_code.c_str());
      return 0;
    }
    if (*export_cmd) {
      JobInfo job = load_job_file(ex_job);
      if (job.rig_id.empty()) job.rig_id = "rig-a-01";
      GpkgStore store(ex_gpkg, Crs{ex_epsg});
      const IsoxmlExport e = export_isoxml(store, job, ex_dir);
      std::printf("%s: %ld time log records, %.4f ha, %.3f L\n", e.taskdata_path.c_str(), e.records, e.area_ha,
                  e.volume_l);
      return 0;
    }
    if (*import_cmd) {
      const Prescription p = import_treatment_zones(im_file, im_task);
      nlohmann::json fc{{"type", "FeatureCollection"}, {"features", nlohmann::json::array()}};
      for (const TreatmentZone& z : p.zones) {
        for (const auto& poly : z.polygons) {
          nlohmann::json rings = nlohmann::json::array();
          for (const ZoneRing& r : poly) {
            nlohmann::json pts = nlohmann::json::array();
            for (const LonLat& ll : r.points) pts.push_back({ll.lon, ll.lat});
            if (!r.points.empty()) pts.push_back({r.points.front().lon, r.points.front().lat});
            rings.push_back(pts);
          }
          fc["features"].push_back({{"type", "Feature"},
                                    {"properties", {{"zone", z.code}, {"name", z.designator}, {"rate_lpha", z.rate_lpha}}},
                                    {"geometry", {{"type", "Polygon"}, {"coordinates", rings}}}});
        }
      }
      std::printf("%s\n", fc.dump(1).c_str());
      return 0;
    }
  } catch (const JobFileError& e) {
    std::fprintf(stderr, "spray-record: job refused: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spray-record: %s\n", e.what());
    return 1;
  }
  return 0;
}
