#include "spray/field/io/job_file.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace spray::field;
using namespace spray::field::io;

namespace {
std::string fixture(const std::string& name) {
  const char* src = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(src ? src : ".") + "/field/io/test/fixtures/" + name;
}
std::string read(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
// The fixture job with `from` replaced by `to`, written to a temporary file with absolute map paths.
std::string variant(const std::string& from, const std::string& to) {
  std::string s = read(fixture("job.toml"));
  for (const char* m : {"boundary.geojson", "prescription.geojson", "route.geojson"}) {
    const auto at = s.find(std::string("\"") + m + "\"");
    if (at != std::string::npos) s.replace(at, std::string(m).size() + 2, "\"" + fixture(m) + "\"");
  }
  if (!from.empty()) {
    const auto at = s.find(from);
    if (at == std::string::npos) throw std::runtime_error("variant: no " + from);
    s.replace(at, from.size(), to);
  }
  const auto p = std::filesystem::temp_directory_path() / ("spray_job_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(p) << s;
  return p.string();
}
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(JobFile, LoadsTheFixtureJob) {
  const Job job = load_job(fixture("job.toml"), {});
  EXPECT_EQ(job.id, "fixture-001");
  EXPECT_EQ(job.boom.section_widths_m.size(), 4u);
  EXPECT_DOUBLE_EQ(job.boom.antenna_to_boom_m, 1.5);
  EXPECT_EQ(job.nozzles_per_section, (std::vector<int>{6, 6, 6, 6}));
  EXPECT_EQ(job.section_control.partly_out, PartlyOutRule::BothEdgesOut);
  EXPECT_EQ(job.map.zones().size(), 3u);
  EXPECT_EQ(job.route.size(), 2u);
  EXPECT_EQ(job.planned_speeds_mps, (std::vector<double>{2.0, 2.8}));
  EXPECT_EQ(job.map.frame().crs, "EPSG:32631");
  // ISO 03 at 0.5 m in 1–6 bar: 220 L/ha at 2.8 m/s needs 7.1 bar. One warning, with the window.
  ASSERT_EQ(job.warnings.size(), 1u);
  const std::string& w = job.warnings[0].message;
  EXPECT_NE(w.find("zone north"), std::string::npos) << w;
  EXPECT_NE(w.find("2.8 m/s"), std::string::npos) << w;
  EXPECT_NE(w.find("holds between"), std::string::npos) << w;
}

// section_control.reopen_min_m: read, 0 unless set, refused outside 0–10 m naming the key.
TEST(JobFile, ReopenMinIsReadAndRangeChecked) {
  EXPECT_DOUBLE_EQ(load_job(fixture("job.toml"), {}).section_control.reopen_min_m, 0.0);
  const std::string set = variant("[section_control]\n", "[section_control]\nreopen_min_m = 1.5\n");
  EXPECT_DOUBLE_EQ(load_job(set, {}).section_control.reopen_min_m, 1.5);
  const std::string bad = variant("[section_control]\n", "[section_control]\nreopen_min_m = -1\n");
  EXPECT_NE(error_of([&] { load_job(bad, {}); }).find("section_control.reopen_min_m"), std::string::npos)
      << error_of([&] { load_job(bad, {}); });
}

TEST(JobFile, RateTheNozzlesCannotGiveWarnsAtEachSpeed) {
  const Job job = load_job(variant("\"" + fixture("prescription.geojson") + "\"", "\"" + fixture("prescription_high_rate.geojson") + "\""), {});
  int heavy = 0;
  for (const auto& w : job.warnings) heavy += w.message.find("zone heavy") != std::string::npos;
  EXPECT_EQ(heavy, 2) << job.warnings.size();
}

TEST(JobFile, UnknownTopLevelTableNamesLineAndColumn) {
  const std::string p = variant("[gnss]", "[sprayer]\nx = 1\n[gnss]");
  const std::string e = error_of([&] { load_job(p, {}); });
  EXPECT_NE(e.find(p + ":22:2: [sprayer]: unknown table"), std::string::npos) << e;
}

TEST(JobFile, UnknownKeyAndBadValuesNameTheKey) {
  std::string e = error_of([&] { load_job(variant("antenna_to_boom_m = 1.5", "antena_to_boom_m = 1.5"), {}); });
  EXPECT_NE(e.find(":21:1: boom.antena_to_boom_m: unknown key"), std::string::npos) << e;
  e = error_of([&] { load_job(variant("partly_out = \"both\"", "partly_out = \"half\""), {}); });
  EXPECT_NE(e.find("section_control.partly_out: must be either or both"), std::string::npos) << e;
  e = error_of([&] { load_job(variant("section_widths_m = [3, 3, 3, 3]", "section_widths_m = [3, -3, 3, 3]"), {}); });
  EXPECT_NE(e.find("boom.section_widths_m: each value must be in"), std::string::npos) << e;
  e = error_of([&] { load_job(variant("id = \"fixture-001\"\n", ""), {}); });
  EXPECT_NE(e.find("job.id: required"), std::string::npos) << e;
  e = error_of([&] { load_job(variant("coverage_threshold = 0.5", "coverage_threshold = \"half\""), {}); });
  EXPECT_NE(e.find("section_control.coverage_threshold: must be a number"), std::string::npos) << e;
}

TEST(JobFile, ABadMapRefusesTheWholeJob) {
  const std::string e = error_of([&] {
    load_job(variant("\"" + fixture("prescription.geojson") + "\"", "\"" + fixture("prescription_overlap.geojson") + "\""), {});
  });
  EXPECT_NE(e.find("prescription_overlap.geojson: feature 0 (south)"), std::string::npos) << e;
}
