// The shipped rig configurations load, and the binding reports errors at the right key.
#include "spray/daemon/rig_config.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace spray::daemon {
namespace {

std::string repo(const std::string& rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/" + rel;
}

TEST(RigConfig, EveryShippedRigConfigLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(repo("config"))) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".toml" || name.rfind("rig-", 0) != 0) continue;
    SCOPED_TRACE(name);
    const ConfigDocument doc = ConfigDocument::load_file(e.path().string());
    EXPECT_NO_THROW(load_rig_config(doc));
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(RigConfig, DefaultIsRigAWithSlidingModeLaw2) {
  const ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  const RigConfig c = load_rig_config(doc);
  EXPECT_EQ(c.rig_name, "rig-a");
  EXPECT_EQ(c.controllers.active, "smc2");
  EXPECT_EQ(c.loop_rate_hz, 1000.0);
  EXPECT_EQ(c.loop.nozzles_per_section.size(), 4u);
  EXPECT_TRUE(std::filesystem::exists(c.dbc_path));
  // The simulated boom is the configured boom.
  EXPECT_EQ(c.sim.rig_a.boom.nozzles_per_section, c.loop.nozzles_per_section);
  EXPECT_DOUBLE_EQ(c.sim.rig_a.boom.nozzle_q_ref_lpm, 1.2);
}

TEST(RigConfig, OverrideOutOfRangeNamesTheKey) {
  ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  doc.apply_override("controller.smc2.E=2000");
  try {
    load_rig_config(doc);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "controller.smc2.E");
    EXPECT_NE(std::string(e.what()).find("--set controller.smc2.E"), std::string::npos) << e.what();
  }
}

// The speed fusion's diagnosis in simulation: off by default, one of its names, else an error at the key.
TEST(RigConfig, SpeedFusionDiagnosisTruthIsNoneByDefaultAndNamed) {
  ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  EXPECT_EQ(load_rig_config(doc).loop.speed_truth, ControlLoopConfig::SpeedTruth::None);
  doc.apply_override("speed_fusion.diagnosis_truth=\"lead_accel\"");
  EXPECT_EQ(load_rig_config(doc).loop.speed_truth, ControlLoopConfig::SpeedTruth::LeadAccel);
  doc.apply_override("speed_fusion.diagnosis_truth=\"exact\"");
  try {
    load_rig_config(doc);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "speed_fusion.diagnosis_truth");
  }
}

// 64 sections, what the shipped DBC's 8-byte mask frames carry; 65 is refused at the key.
TEST(RigConfig, SixtyFourSectionsAndNoMore) {
  auto per = [](int n) {
    std::string s = "nozzles.per_section=[";
    for (int i = 0; i < n; ++i) s += i ? ",1" : "1";
    return s + "]";
  };
  ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  doc.apply_override(per(64));
  const RigConfig c = load_rig_config(doc);
  EXPECT_EQ(c.loop.nozzles_per_section.size(), 64u);
  EXPECT_EQ(c.io.sections.section_count, 64);
  ConfigDocument doc65 = ConfigDocument::load_file(repo("config/rig-a.toml"));
  doc65.apply_override(per(65));
  try {
    load_rig_config(doc65);
    FAIL() << "65 sections accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "nozzles.per_section");
    EXPECT_NE(std::string(e.what()).find("needs 1 to 64 sections"), std::string::npos) << e.what();
  }
}

TEST(RigConfig, IoPriorityMustStayBelowTheLoop) {
  ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  doc.apply_override("loop.io_priority=85");
  EXPECT_THROW(load_rig_config(doc), ConfigError);
}

TEST(RigConfig, MissingDbcIsAnErrorAtTheKey) {
  ConfigDocument doc = ConfigDocument::load_file(repo("config/rig-a.toml"));
  doc.apply_override("can.dbc=\"no-such.dbc\"");
  try {
    load_rig_config(doc);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "can.dbc");
  }
}

}  // namespace
}  // namespace spray::daemon
