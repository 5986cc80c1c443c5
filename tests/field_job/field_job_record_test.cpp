// spray-rigd --sim --job FILE --record OUT.gpkg on the fixture field: the as-applied GeoPackage
// is sound, its job record agrees with the report's true figures (the simulator's true valve
// states and flows, independent of the record) within 1 %, holds every field 2023/564 names, and
// a second run on the same file resumes the coverage so it sprays (almost) nothing new.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "spray/daemon/daemon_app.hpp"
#include "spray/record/job_file.hpp"
#include "spray/sim/sim_world.hpp"

using namespace spray::daemon;
namespace fs = std::filesystem;

namespace {
const std::string kFixtures = std::string(SPRAY_TEST_SOURCE_DIR) + "/field/io/test/fixtures";

DaemonOptions fixture_job(const std::string& gpkg) {
  DaemonOptions o;
  o.config = std::string(SPRAY_TEST_SOURCE_DIR) + "/config/rig-a.toml";
  o.job = kFixtures + "/job.toml";
  o.sim = true;
  o.quiet = true;
  o.print_summary = false;
  o.record_gpkg = gpkg;
  o.sets = {"nozzles.per_section=[6,6,6,6]", "nozzles.iso_size=\"04\"", "sim.rig_a.pump_flow_lpm=80",
            "sim.rig_a.nominal_nozzles=24", "controller.smc2.pump_flow_lpm=80",
            "controller.smc2.nominal_nozzles=24"};
  return o;
}

fs::path fresh_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string(name) + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string integrity(const std::string& path) {
  sqlite3* db = nullptr;
  std::string out = "cannot open";
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
      out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return out;
}

DaemonOutcome run(DaemonOptions o) {
  std::atomic<bool> stop{false};
  o.stop = &stop;
  return run_daemon(o);
}
}  // namespace

TEST(FieldJobRecord, JobRecordMatchesTheTrueFiguresAndResumeSpraysNothingTwice) {
  const fs::path dir = fresh_dir("field-job-record");
  const std::string gpkg = (dir / "job.gpkg").string();
  const DaemonOutcome a = run(fixture_job(gpkg));
  ASSERT_EQ(a.exit_code, 0);
  ASSERT_TRUE(a.report.contains("record")) << a.report.dump(1);
  const auto& rec = a.report["record"];
  EXPECT_EQ(rec["dropped_samples"].get<uint64_t>(), 0u);
  EXPECT_GT(rec["written"].get<long>(), 100);
  EXPECT_EQ(integrity(gpkg), "ok");
  EXPECT_EQ(a.report["loop"]["heap_allocations"].get<uint64_t>(), 0u);

  // Treated area and volume against the simulator's truth (true sprayed area, true flows).
  const auto& f = a.report["field"];
  const auto& jr = rec["job_record"];
  const double true_ha = f["sprayed_area_m2"].get<double>() / 1e4, true_l = f["volume_l"].get<double>();
  const double rec_ha = jr["treated_area_ha"].get<double>(), rec_l = jr["volume_l"].get<double>();
  std::printf("record: treated %.4f ha vs true %.4f ha (%+.2f %%); volume %.2f L vs true %.2f L (%+.2f %%)\n", rec_ha,
              true_ha, 100 * (rec_ha / true_ha - 1), rec_l, true_l, 100 * (rec_l / true_l - 1));
  ASSERT_GT(true_ha, 0.1);
  EXPECT_NEAR(rec_ha / true_ha, 1.0, 0.01);
  EXPECT_NEAR(rec_l / true_l, 1.0, 0.01);

  // Every field the Annex of 2023/564 names (bbch is "where relevant": present, may be null).
  for (const char* k : {"operator", "start", "end", "dose", "product_quantity", "volume_l", "treated_area_ha",
                        "treated_area", "field_name", "applied_rate_lpha"})
    EXPECT_TRUE(jr.contains(k)) << k;
  EXPECT_EQ(jr["operator"], "Test");
  EXPECT_EQ(jr["product"]["name"], "P");
  EXPECT_EQ(jr["product"]["authorisation_number"], "NL-1");
  EXPECT_EQ(jr["crop"]["eppo_code"], "TRZAW");
  EXPECT_TRUE(jr["crop"].contains("bbch"));
  EXPECT_EQ(jr["treated_area"]["geometry"]["type"], "MultiPolygon");
  EXPECT_EQ(jr["treated_area"]["crs"], "EPSG:32631");
  EXPECT_LT(jr["start_s"].get<double>(), jr["end_s"].get<double>());

  // Resume: the same job on the same file paints the planner's coverage from the records first.
  const DaemonOutcome b = run(fixture_job(gpkg));
  ASSERT_EQ(b.exit_code, 0);
  const auto& rb = b.report["record"];
  ASSERT_TRUE(rb["resumed"].is_object()) << rb.dump(1);
  EXPECT_EQ(rb["resumed"]["records"].get<long>(), rec["written"].get<long>());
  const double again_ha = b.report["field"]["sprayed_area_m2"].get<double>() / 1e4;
  const double union_ha = rb["job_record"]["treated_area_ha"].get<double>();
  const double field_ha = f["field_area_ha"].get<double>();
  std::printf("resume: second run sprays %.4f ha (first %.4f ha); treated area %.4f -> %.4f ha (+%.3f %% of the field)\n",
              again_ha, true_ha, rec_ha, union_ha, 100 * (union_ha - rec_ha) / field_ha);
  EXPECT_LT(again_ha, 0.03 * true_ha);
  EXPECT_LT(union_ha - rec_ha, 0.005 * field_ha);
  EXPECT_EQ(integrity(gpkg), "ok");
  fs::remove_all(dir);
}

TEST(FieldJobRecord, BadJobTablesAreRefusedBeforeTheRun) {
  const fs::path dir = fresh_dir("field-job-record-bad");
  std::ifstream in(kFixtures + "/job.toml");
  std::stringstream text;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("authorisation_number", 0) == 0) continue;  // a required key left out
    for (const char* m : {"boundary.geojson", "prescription.geojson", "route.geojson"})
      if (auto p = line.find(m); p != std::string::npos) line.replace(p, std::string(m).size(), kFixtures + "/" + m);
    text << line << "\n";
  }
  std::ofstream(dir / "job.toml") << text.str();
  DaemonOptions o = fixture_job((dir / "job.gpkg").string());
  o.job = (dir / "job.toml").string();
  try {
    run(o);
    FAIL() << "a job without product.authorisation_number ran";
  } catch (const spray::record::JobFileError& e) {
    EXPECT_NE(std::string(e.what()).find("product.authorisation_number"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("job.toml:"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "job.gpkg"));  // refused before anything was written
  fs::remove_all(dir);
}

// The supervisor's faults that occurred go into the job record: the transducer falls silent for
// 1 s mid-job; the record lists pressure_stale raised and cleared, at the simulated times.
TEST(FieldJobRecord, SupervisorFaultsThatOccurredAreInTheJobRecord) {
  const fs::path dir = fresh_dir("field-job-record-faults");
  DaemonOptions o = fixture_job((dir / "job.gpkg").string());
  o.sim_script = [](double t, spray::sim::SimWorld& w) { w.nodes().faults().pressure_silent = t >= 20.0 && t < 21.0; };
  const DaemonOutcome r = run(o);
  ASSERT_EQ(r.exit_code, 0);
  const auto& jr = r.report["record"]["job_record"];
  int raised = 0, cleared = 0;
  for (const auto& f : jr["faults"]) {
    std::printf("job record fault: %s %s (%s)\n", f["time"].get<std::string>().c_str(), f["code"].get<std::string>().c_str(),
                f["text"].get<std::string>().c_str());
    raised += f["code"] == "pressure_stale";
    cleared += f["code"] == "pressure_stale_cleared";
  }
  EXPECT_EQ(raised, 1) << jr["faults"].dump(1);
  EXPECT_EQ(cleared, 1) << jr["faults"].dump(1);
  // Same in the GeoPackage's job_faults table, with a time stamp inside the job.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2((dir / "job.gpkg").c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT count(*) FROM job_faults WHERE code LIKE 'pressure_stale%'", -1, &st, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 2);
  sqlite3_finalize(st);
  sqlite3_close(db);
  fs::remove_all(dir);
}
