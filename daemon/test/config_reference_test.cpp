#include "spray/daemon/config_reference.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "spray/daemon/config_document.hpp"

using namespace spray::daemon;

namespace {
std::string config_dir() {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/config";
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "\n  " + x;
  return s;
}
}  // namespace

TEST(ConfigReference, EveryKeyHasAMeaning) {
  const ConfigReference ref = collect_config_reference(config_dir());
  ASSERT_GT(ref.keys.size(), 100u);
  const auto missing = keys_without_meaning(ref);
  EXPECT_TRUE(missing.empty()) << "keys read without a meaning in daemon/src/config_key_meanings.cpp:"
                               << join(missing);
  const auto orphans = meanings_without_key(ref);
  EXPECT_TRUE(orphans.empty()) << "meanings of keys no code reads (renamed or removed?):"
                               << join(orphans);
}

TEST(ConfigReference, RecordsTypeDefaultAndRangeOfEachRead) {
  const ConfigDocument doc = ConfigDocument::parse(
      "[t]\nx = 2\n[[rows]]\nk = 1.5\n[[rows]]\nk = 2.5\n", "test.toml");
  const ConfigView t = doc.root().table("t");
  (void)t.get_or<int64_t>("x", 7, {0, 10});
  (void)t.get_or<double>("y_ms", 0.5, Range::positive());
  (void)t.get_enum("mode", {"a", "b"}, "a");
  for (const auto& row : doc.root().array_of_tables("rows")) (void)row.require<double>("k");
  const auto& uses = doc.key_uses();
  ASSERT_EQ(uses.size(), 4u);
  EXPECT_EQ(uses[0].path, "t.x");
  EXPECT_EQ(uses[0].type, "integer");
  EXPECT_EQ(uses[0].default_value, "7");
  EXPECT_EQ(uses[0].allowed, "in [0, 10]");
  EXPECT_EQ(uses[1].default_value, "0.5");
  EXPECT_EQ(uses[1].allowed, "> 0");
  EXPECT_EQ(uses[2].allowed, "one of 'a', 'b'");
  EXPECT_EQ(uses[2].default_value, "\"a\"");
  EXPECT_EQ(uses[3].path, "rows[].k");  // one entry for every row
  EXPECT_TRUE(uses[3].required);
  EXPECT_EQ(unit_from_key_name("t.y_ms"), "ms");
  EXPECT_EQ(unit_from_key_name("controller.smc2.rest_min_rate_deg_s"), "°/s");
  EXPECT_EQ(unit_from_key_name("rig.name"), "");
}

TEST(ConfigReference, PageListsEveryKeyOnce) {
  const ConfigReference ref = collect_config_reference(config_dir());
  const std::string md = config_reference_markdown(ref);
  EXPECT_NE(md.find("## [loop]"), std::string::npos);
  EXPECT_NE(md.find("| `cpu_dma_latency_us` | integer | `0` |"), std::string::npos);
  EXPECT_EQ(ref.files.front(), "rig-a.toml");
  const auto rows = static_cast<std::size_t>(std::count(md.begin(), md.end(), '\n'));
  EXPECT_GT(rows, ref.keys.size());
}
