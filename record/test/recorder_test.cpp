#include "spray/record/recorder.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "spray/record/synthetic_job.hpp"

using namespace spray::record;

TEST(Recorder, CommitsEachClosedIntervalAndRecordsFixFaults) {
  const auto dir = std::filesystem::temp_directory_path() / ("spray_recorder_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  GpkgStore store((dir / "r.gpkg").string(), Crs{32631});
  SyntheticJob sj;
  sj.sections = 4;
  sj.boom_width_m = 8.0;
  sj.degraded_from_s = 5.0;
  sj.degraded_to_s = 7.0;
  JobInfo job;
  job.id = "job-r";
  job.rig_id = "rig-a-01";
  job.field_name = "F";
  job.operator_name = "O";
  job.target_rate_lpha = 200.0;
  job.product = {"P", "NL-1", 1.5, "l"};
  job.crop = {"TRZAW", 31};
  Recorder rec(store, regular_boom(4, 4, 0.5), job);
  int committed_after_1s = 0;
  for (long k = 0; k <= 100; ++k) {
    const int n = rec.consume(sj.sample(k));
    if (k == 10) committed_after_1s = n;
  }
  EXPECT_EQ(committed_after_1s, 4);          // the first second closed: one record per section
  EXPECT_EQ(store.count("job-r"), 10 * 4);   // committed before finish(): 10 whole seconds
  const auto j = rec.finish();
  EXPECT_EQ(j["records"], 40);
  ASSERT_EQ(j["faults"].size(), 2U);
  EXPECT_EQ(j["faults"][0]["code"], "gnss_fix_degraded");
  EXPECT_EQ(j["faults"][1]["code"], "gnss_fix_restored");
  // Worst fix of the degraded seconds is kept on their records.
  int float_records = 0;
  for (const auto& r : store.read("job-r")) float_records += r.fix_quality == 5;
  EXPECT_EQ(float_records, 2 * 4);
}

TEST(Recorder, AFixBetterThanTheRequiredOneIsNoFault) {
  const auto dir = std::filesystem::temp_directory_path() / ("spray_recorder_rank_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  GpkgStore store((dir / "r.gpkg").string(), Crs{32631});
  JobInfo job;
  job.id = "job-f";
  job.rig_id = "rig-a-01";
  job.field_name = "F";
  job.operator_name = "O";
  job.target_rate_lpha = 200.0;
  job.product = {"P", "NL-1", 1.5, "l"};
  job.crop = {"TRZAW", 31};
  Recorder rec(store, regular_boom(2, 2, 0.5), job, 1.0, /*required_fix=*/5);  // RTK float required
  SyntheticJob sj;
  sj.sections = 2;
  sj.boom_width_m = 2.0;
  // Float, then RTK fixed (better: no fault), then DGPS (below: a fault), then float again.
  const int fixes[] = {5, 4, 4, 2, 5};
  for (long k = 0; k < 50; ++k) {
    auto s = sj.sample(k);
    s.fix_quality = fixes[k / 10];
    rec.consume(s);
  }
  const auto j = rec.finish();
  ASSERT_EQ(j["faults"].size(), 2U);
  EXPECT_EQ(j["faults"][0]["code"], "gnss_fix_degraded");
  EXPECT_EQ(j["faults"][1]["code"], "gnss_fix_restored");
  const auto f = store.faults("job-f");
  ASSERT_EQ(f.size(), 2U);
  EXPECT_DOUBLE_EQ(f[0].t_s, sj.sample(30).t_s);  // at the DGPS fix, not at the RTK fixed one
  EXPECT_DOUBLE_EQ(f[1].t_s, sj.sample(40).t_s);
  std::filesystem::remove_all(dir);
}
