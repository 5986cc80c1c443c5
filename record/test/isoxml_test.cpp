#include "spray/record/isoxml.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <pugixml.hpp>

#include "spray/record/as_applied.hpp"

using namespace spray::record;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("spray_isoxml_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const char* kPrescription = R"(<?xml version="1.0" encoding="UTF-8"?>
<ISO11783_TaskData VersionMajor="4" VersionMinor="3" DataTransferOrigin="1">
  <PDT A="PDT1" B="Example 500 SC"/>
  <TSK A="TSK1" B="wheat-north" G="1" H="1">
    <TZN A="1" B="base">
      <PDV A="0001" B="2000000" C="PDT1"/>
    </TZN>
    <TZN A="2" B="low">
      <PDV A="0001" B="1500000" C="PDT1"/>
      <PLN A="10">
        <LSN A="1"><PNT A="2" C="52.0000" D="5.0000"/><PNT A="2" C="52.0000" D="5.0010"/><PNT A="2" C="52.0010" D="5.0010"/><PNT A="2" C="52.0010" D="5.0000"/></LSN>
        <LSN A="2"><PNT A="2" C="52.0004" D="5.0004"/><PNT A="2" C="52.0004" D="5.0006"/><PNT A="2" C="52.0006" D="5.0006"/></LSN>
      </PLN>
    </TZN>
    <TZN A="3" B="buffer">
      <PDV A="0001" B="0" C="PDT1"/>
      <PLN A="10"><LSN A="1"><PNT A="2" C="52.0" D="5.002"/><PNT A="2" C="52.0" D="5.003"/><PNT A="2" C="52.001" D="5.003"/></LSN></PLN>
    </TZN>
  </TSK>
</ISO11783_TaskData>
)";

}  // namespace

TEST(IsoxmlImport, TreatmentZonesBecomePolygonsAndRates) {
  const auto d = temp_dir("import");
  std::ofstream(d / "TASKDATA.XML") << kPrescription;
  const Prescription p = import_treatment_zones((d / "TASKDATA.XML").string());
  EXPECT_EQ(p.task_designator, "wheat-north");
  EXPECT_EQ(p.default_zone_code, 1);
  ASSERT_EQ(p.zones.size(), 3U);
  EXPECT_NEAR(p.zones[0].rate_lpha, 200.0, 1e-9);
  EXPECT_TRUE(p.zones[0].polygons.empty());
  EXPECT_NEAR(p.zones[1].rate_lpha, 150.0, 1e-9);
  ASSERT_EQ(p.zones[1].polygons.size(), 1U);
  ASSERT_EQ(p.zones[1].polygons[0].size(), 2U);
  EXPECT_TRUE(p.zones[1].polygons[0][0].exterior);
  EXPECT_FALSE(p.zones[1].polygons[0][1].exterior);  // a hole
  EXPECT_NEAR(p.zones[1].polygons[0][0].points[1].lon, 5.001, 1e-12);
  EXPECT_NEAR(p.zones[1].polygons[0][0].points[1].lat, 52.0, 1e-12);
  EXPECT_EQ(p.zones[2].rate_lpha, 0.0);  // a 0-rate zone: do not spray
}

TEST(IsoxmlImport, MalformedInputNamesFileAndElement) {
  const auto d = temp_dir("bad");
  std::string bad = kPrescription;
  bad.replace(bad.find("D=\"5.0010\""), 10, "D=\"east\"");
  std::ofstream(d / "TASKDATA.XML") << bad;
  try {
    import_treatment_zones((d / "TASKDATA.XML").string());
    FAIL() << "accepted";
  } catch (const IsoxmlError& e) {
    EXPECT_NE(std::string(e.what()).find("TSK wheat-north TZN A=2 PNT: attribute D is missing or not a number"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(d / "broken.xml") << "<ISO11783_TaskData><TSK";
  EXPECT_THROW(import_treatment_zones((d / "broken.xml").string()), IsoxmlError);
  EXPECT_THROW(import_treatment_zones((d / "TASKDATA.XML").string(), "no-such-task"), IsoxmlError);
}

TEST(IsoxmlExport, TaskAndBinaryTimeLogMatchTheRecords) {
  const auto d = temp_dir("export");
  GpkgStore store((d / "j.gpkg").string(), Crs{32631});
  IntervalAggregator agg(regular_boom(2, 4, 0.5, {1.2, 3.0}), "job-x", "rig-a-01");
  for (int k = 0; k <= 30; ++k) {
    AsAppliedSample s;
    s.t_s = 1767261600.0 + 0.1 * k;
    s.x = 500000.0 + 0.2 * k;
    s.y = 5800000.0;
    s.speed_mps = 2.0;
    s.pressure_bar = 3.0;
    s.fix_quality = 4;
    s.section_open = 0b11;
    agg.add(s);
  }
  store.write(agg.take());
  JobInfo job;
  job.id = "job-x";
  job.rig_id = "rig-a-01";
  job.field_name = "F";
  job.operator_name = "O";
  job.target_rate_lpha = 200;
  job.product = {"P", "NL-1", 1.0, "l"};
  job.crop = {"TRZAW", std::nullopt};
  const IsoxmlExport e = export_isoxml(store, job, d.string());
  EXPECT_EQ(e.records, 6);  // 3 s × 2 sections
  EXPECT_NEAR(e.area_ha, 6 * 4.0 * 1e-4, 1e-9);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_file(e.taskdata_path.c_str()));
  const pugi::xml_node tsk = doc.child("ISO11783_TaskData").child("TSK");
  EXPECT_STREQ(tsk.attribute("B").value(), "job-x");
  EXPECT_STREQ(tsk.child("TLG").attribute("A").value(), "TLG00001");
  EXPECT_STREQ(doc.child("ISO11783_TaskData").child("CTP").attribute("B").value(), "TRZAW");
  // Each binary record: 6 time + 9 position + 1 count + 4 × (1 + 4) values = 36 bytes.
  EXPECT_EQ(fs::file_size(d / "TASKDATA" / "TLG00001.BIN"), 6U * 36U);
  pugi::xml_document tlg;
  ASSERT_TRUE(tlg.load_file((d / "TASKDATA" / "TLG00001.XML").c_str()));
  EXPECT_EQ(std::distance(tlg.child("TIM").children("DLV").begin(), tlg.child("TIM").children("DLV").end()), 8);
}
