#include "spray/record/job_file.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

using spray::record::JobFileError;
using spray::record::parse_job_text;

namespace {

const std::string kGood = R"([job]
id = "demo-2026-001"
rig_id = "rig-a-01"
field_name = "Hoge Akker"
operator = "A. Farmer"
target_rate_lpha = 200.0

[product]
name = "Example 500 SC"
authorisation_number = "NL-12345"
dose_per_ha = 1.5
dose_unit = "l"

[crop]
eppo_code = "TRZAW"
bbch = 31

[maps]
boundary = "boundary.geojson"
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::string error_of(const std::string& text) {
  try {
    parse_job_text(text, "job.toml");
  } catch (const JobFileError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(JobFile, ReadsEveryField) {
  const auto j = parse_job_text(kGood, "job.toml");
  EXPECT_EQ(j.id, "demo-2026-001");
  EXPECT_EQ(j.rig_id, "rig-a-01");
  EXPECT_EQ(j.field_name, "Hoge Akker");
  EXPECT_EQ(j.operator_name, "A. Farmer");
  EXPECT_DOUBLE_EQ(j.target_rate_lpha, 200.0);
  EXPECT_EQ(j.product.name, "Example 500 SC");
  EXPECT_EQ(j.product.authorisation_number, "NL-12345");
  EXPECT_DOUBLE_EQ(j.product.dose_per_ha, 1.5);
  EXPECT_EQ(j.product.dose_unit, "l");
  EXPECT_EQ(j.crop.eppo_code, "TRZAW");
  ASSERT_TRUE(j.crop.bbch.has_value());
  EXPECT_EQ(*j.crop.bbch, 31);
}

TEST(JobFile, OptionalFieldsMayBeAbsent) {
  std::string t = replace(kGood, "rig_id = \"rig-a-01\"\n", "");
  t = replace(t, "bbch = 31\n", "");
  t = replace(t, "dose_unit = \"l\"\n", "");
  const auto j = parse_job_text(t, "job.toml");
  EXPECT_TRUE(j.rig_id.empty());
  EXPECT_FALSE(j.crop.bbch.has_value());
  EXPECT_TRUE(j.parcel_id.empty());
  const auto p = parse_job_text(replace(kGood, "operator =", "parcel_id = \"NL-LPIS-4711\"\noperator ="), "job.toml");
  EXPECT_EQ(p.parcel_id, "NL-LPIS-4711");
  EXPECT_EQ(j.product.dose_unit, "l");
}

TEST(JobFile, MissingRequiredKeyNamesTableAndKey) {
  EXPECT_EQ(error_of(replace(kGood, "authorisation_number = \"NL-12345\"\n", "")),
            "job.toml:8:1: product.authorisation_number: required key is missing");
  EXPECT_EQ(error_of(replace(kGood, "operator = \"A. Farmer\"\n", "")),
            "job.toml:1:1: job.operator: required key is missing");
}

TEST(JobFile, MalformedValuesNameLineAndColumn) {
  EXPECT_EQ(error_of(replace(kGood, "bbch = 31", "bbch = 130")),
            "job.toml:16:8: crop.bbch: 130 is out of range: must be in [0, 99]");
  EXPECT_EQ(error_of(replace(kGood, "target_rate_lpha = 200.0", "target_rate_lpha = \"200\"")),
            "job.toml:6:20: job.target_rate_lpha: must be a number [L/ha]");
  EXPECT_EQ(error_of(replace(kGood, "target_rate_lpha = 200.0", "target_rate_lpha = -5.0")),
            "job.toml:6:20: job.target_rate_lpha: -5 is out of range: must be in (0, 2000] L/ha");
  EXPECT_EQ(error_of(replace(kGood, "dose_unit = \"l\"", "dose_unit = \"gal\"")),
            "job.toml:12:13: product.dose_unit: 'gal' is not a unit: must be \"l\" or \"kg\"");
  EXPECT_EQ(error_of(replace(kGood, "eppo_code = \"TRZAW\"", "eppo_code = \"wheat\"")),
            "job.toml:15:13: crop.eppo_code: 'wheat' is not an EPPO code (5-6 upper-case letters or digits, e.g. TRZAW)");
  EXPECT_EQ(error_of(replace(kGood, "field_name = \"Hoge Akker\"", "field_name = \"  \"")),
            "job.toml:4:14: job.field_name: must not be empty");
}

TEST(JobFile, UnknownKeyAndMissingTableAreRefused) {
  EXPECT_EQ(error_of(replace(kGood, "bbch = 31", "bbch = 31\nvariety = \"x\"")),
            "job.toml:17:1: crop.variety: unknown key (known in [crop]: eppo_code, bbch)");
  const std::string no_crop = kGood.substr(0, kGood.find("[crop]")) + "[maps]\n";
  EXPECT_EQ(error_of(no_crop), "job.toml:1:1: crop: missing table [crop] (required by the job record)");
}

TEST(JobFile, TomlSyntaxErrorIsAJobFileError) {
  const std::string e = error_of(replace(kGood, "id = \"demo-2026-001\"", "id = \"demo"));
  EXPECT_EQ(e.rfind("job.toml:2:", 0), 0U) << e;
}

TEST(JobFile, MissingFileNamesIt) {
  EXPECT_THROW(spray::record::load_job_file("/nonexistent/job.toml"), JobFileError);
}

// The job files shipped in config/ (the field job's demo among them, when present) pass the record's
// checks: a shipped job is never refused at start.
TEST(JobFile, ShippedJobFilesAreAccepted) {
  const char* src = std::getenv("SPRAY_SOURCE_DIR");
  if (src == nullptr) GTEST_SKIP() << "SPRAY_SOURCE_DIR not set";
  int n = 0;
  for (const char* rel : {"config/jobs/demo-job.toml", "config/fields/demo/job.toml"}) {
    const std::string path = std::string(src) + "/" + rel;
    if (!std::ifstream(path)) continue;
    EXPECT_NO_THROW(spray::record::load_job_file(path)) << path;
    ++n;
  }
  EXPECT_GE(n, 1);
}
