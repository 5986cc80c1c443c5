#include "spray/record/geopackage.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "spray/record/job_record.hpp"

using namespace spray::record;

namespace {

std::filesystem::path temp_gpkg(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("spray_record_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::filesystem::remove(p);
  std::filesystem::remove(p.string() + "-wal");
  std::filesystem::remove(p.string() + "-shm");
  return p;
}

// Two passes of a 3-section boom, 10 s each, back to back across the field.
std::vector<AsAppliedRecord> two_passes(const std::string& job) {
  IntervalAggregator agg(regular_boom(3, 4, 0.5, {1.2, 3.0}), job, "rig-a-01");
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 0; k <= 100; ++k) {
      AsAppliedSample s;
      s.t_s = 1.7e9 + pass * 20.0 + 0.1 * k;
      s.heading_rad = pass == 0 ? 0.0 : M_PI;
      s.x = pass == 0 ? 0.2 * k : 20.0 - 0.2 * k;
      s.y = pass * 6.0;
      s.speed_mps = 2.0;
      s.pressure_bar = 3.0;
      s.target_rate_lpha = 200.0;
      s.fix_quality = 4;
      s.section_open = k < 100 ? 0b111 : 0;
      agg.add(s);
    }
  }
  agg.flush();
  return agg.take();
}

}  // namespace

TEST(GeoPackage, WritesReadsAndRefusesDuplicates) {
  const auto path = temp_gpkg("a.gpkg");
  const auto recs = two_passes("job-1");
  ASSERT_EQ(recs.size(), 60U);  // 2 passes × 10 s × 3 sections
  {
    GpkgStore store(path.string(), Crs{32631});
    EXPECT_EQ(store.write(recs), 60);
    EXPECT_EQ(store.write(recs), 0);  // same keys: nothing inserted twice
  }
  GpkgStore again(path.string(), Crs{32631});
  EXPECT_EQ(again.count("job-1"), 60);
  EXPECT_EQ(again.count("other"), 0);
  const auto back = again.read("job-1");
  ASSERT_EQ(back.size(), recs.size());
  EXPECT_EQ(back[0].ring.size(), recs[0].ring.size());
  EXPECT_NEAR(back[0].ring[2].x, recs[0].ring[2].x, 1e-12);
  EXPECT_NEAR(again.last_t_end("job-1"), 1.7e9 + 30.0, 1e-3);  // the last open step ends at k = 100
  // The GeoPackage required tables and the WAL journal.
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(again.handle(), "PRAGMA journal_mode", -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "wal");
  sqlite3_finalize(st);
  sqlite3_prepare_v2(again.handle(), "PRAGMA application_id", -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 0x47504B47);
  sqlite3_finalize(st);
}

TEST(GeoPackage, ResumeGivesTheCoveredArea) {
  const auto path = temp_gpkg("b.gpkg");
  GpkgStore store(path.string(), Crs{32631});
  store.write(two_passes("job-2"));
  const ResumeState r = resume(store, "job-2");
  EXPECT_EQ(r.records, 60);
  // Two passes 20 m long, 6 m wide.
  EXPECT_NEAR(r.covered.area_m2(), 2 * 20.0 * 6.0, 0.01);
  EXPECT_TRUE(r.covered.contains({10.0, 1.0}));
  EXPECT_TRUE(r.covered.contains({10.0, 5.0}));
  EXPECT_FALSE(r.covered.contains({10.0, 10.0}));
  EXPECT_FALSE(r.covered.contains({25.0, 1.0}));
  EXPECT_EQ(r.covered.polygons().size(), 1U);  // adjacent passes share an edge: one polygon
}

TEST(GeoPackage, JobRecordHasTheRegulationFields) {
  const auto path = temp_gpkg("c.gpkg");
  GpkgStore store(path.string(), Crs{32631});
  store.write(two_passes("job-3"));
  store.write_fault("job-3", {1.7e9 + 5.0, "gnss_fix_lost", "fix lost for 1.2 s"});
  JobInfo job;
  job.id = "job-3";
  job.rig_id = "rig-a-01";
  job.field_name = "Hoge Akker";
  job.operator_name = "A. Farmer";
  job.target_rate_lpha = 200.0;
  job.product = {"Example 500 SC", "NL-12345", 1.5, "l"};
  job.crop = {"TRZAW", 31};
  const auto j = finish_job(store, job);
  for (const char* k : {"operator", "field_name", "product", "crop", "dose", "start", "end", "treated_area_ha",
                        "volume_l", "product_quantity", "applied_rate_lpha", "faults", "treated_area"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["product"]["authorisation_number"], "NL-12345");
  EXPECT_EQ(j["crop"]["eppo_code"], "TRZAW");
  EXPECT_EQ(j["crop"]["bbch"], 31);
  EXPECT_NEAR(j["treated_area_ha"].get<double>(), 0.024, 1e-6);
  // 12 nozzles × 1.2 L/min × 10 s × 2 passes = 4.8 L.
  EXPECT_NEAR(j["volume_l"].get<double>(), 4.8, 1e-3);
  EXPECT_NEAR(j["product_quantity"]["amount"].get<double>(), 4.8 * 1.5 / 200.0, 1e-3);
  EXPECT_NEAR(j["applied_rate_lpha"]["mean"].get<double>(), 200.0, 0.01);
  EXPECT_EQ(j["faults"].size(), 1U);
  EXPECT_EQ(j["start"], "2023-11-14T22:13:20Z");
  EXPECT_EQ(store.job_record_json("job-3"), j.dump());
}

TEST(GeoPackage, OpensInOgrinfoAndPassesIntegrityCheck) {
  const auto path = temp_gpkg("d.gpkg");
  {
    GpkgStore store(path.string(), Crs{32631});
    store.write(two_passes("job-4"));
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "ok");
  sqlite3_finalize(st);
  sqlite3_close(db);
  if (std::system("command -v ogrinfo >/dev/null 2>&1") != 0) GTEST_SKIP() << "ogrinfo (gdal-bin) not installed";
  const std::string cmd = "ogrinfo -ro -so " + path.string() + " as_applied 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_EQ(pclose(p), 0) << out;
  EXPECT_NE(out.find("Feature Count: 60"), std::string::npos) << out;
  EXPECT_NE(out.find("Geometry: Polygon"), std::string::npos) << out;
  EXPECT_EQ(out.find("ERROR"), std::string::npos) << out;
}
