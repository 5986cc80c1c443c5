#include "spray/daemon/config_document.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace spray::daemon {
namespace {

namespace fs = std::filesystem;

// Real files in a per-test temporary directory.
class ConfigDocumentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("spray_config_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

  // Runs f, which must throw ConfigError, and returns the message.
  template <class F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no ConfigError thrown";
    return {};
  }

  fs::path dir_;
};

const char* kGoodRig =
    "# Rig A\n"
    "name = \"rig-a\"\n"
    "period_ms = 1\n"
    "[controller]\n"
    "type = \"smc2\"\n"
    "[controller.smc2]\n"
    "E = 7\n"
    "h_hat_s = 0.15\n"
    "enabled = true\n"
    "[gain_schedule]\n"
    "p_bar = [14.0, 10, 7, 6]\n"
    "[[sections]]\n"
    "width_m = 3.0\n"
    "[[sections]]\n"
    "width_m = 2.5\n";

TEST_F(ConfigDocumentTest, GoodFileReadsEveryTypeAndHasNoUnknownKeys) {
  const auto path = write("rig-a.toml", kGoodRig);
  const auto doc = ConfigDocument::load_file(path);
  const auto root = doc.root();
  EXPECT_EQ(root.require<std::string>("name"), "rig-a");
  EXPECT_EQ(root.get_or<int64_t>("period_ms", 10, Range::closed(1, 100)), 1);
  const auto ctl = root.table("controller");
  EXPECT_EQ(ctl.get_enum("type", {"pi", "smc1", "smc2"}, "pi"), "smc2");
  const auto smc2 = ctl.table("smc2");
  EXPECT_DOUBLE_EQ(smc2.require<double>("E", Range::closed(0, 100)), 7.0);  // integer as double
  EXPECT_DOUBLE_EQ(root.require<double>("controller.smc2.h_hat_s"), 0.15);  // dotted key
  EXPECT_TRUE(smc2.get_or<bool>("enabled", false));
  EXPECT_DOUBLE_EQ(smc2.get_or<double>("a", 5.85), 5.85);  // absent: default
  const auto p = root.get_array<double>("gain_schedule.p_bar");
  ASSERT_EQ(p.size(), 4u);
  EXPECT_DOUBLE_EQ(p[1], 10.0);
  EXPECT_NO_THROW(require_strictly_monotonic(root, "gain_schedule.p_bar", p,
                                             Monotonic::Decreasing, "operating points"));
  const auto sections = root.array_of_tables("sections");
  ASSERT_EQ(sections.size(), 2u);
  EXPECT_DOUBLE_EQ(sections[1].require<double>("width_m", Range::positive()), 2.5);
  EXPECT_DOUBLE_EQ(sections[0].require<double>("width_m"), 3.0);
  EXPECT_TRUE(root.array_of_tables("booms").empty());
  EXPECT_FALSE(root.optional_table("logging").has_value());
  EXPECT_NO_THROW(doc.check_no_unknown_keys());
  EXPECT_EQ(doc.source_name(), path);
}

TEST_F(ConfigDocumentTest, OutOfRangeMessageIsExactlyFileLineColumnKey) {
  const auto path = write("rig.toml", "[controller.smc2]\n# stability needs E < 7.85\nE =   250\n");
  const auto doc = ConfigDocument::load_file(path);
  const auto msg = error_of([&] { doc.view("controller.smc2").require<double>("E", {0, 100}); });
  EXPECT_EQ(msg, path + ":3:7: controller.smc2.E: must be in [0, 100], got 250");
}

TEST_F(ConfigDocumentTest, ConfigErrorIsAnInvalidArgumentWithLocationAndKey) {
  const auto doc = ConfigDocument::parse("x = -1\n", "mem.toml");
  try {
    doc.root().require<double>("x", Range::positive());
    FAIL();
  } catch (const std::invalid_argument& e) {
    const auto* ce = dynamic_cast<const ConfigError*>(&e);
    ASSERT_NE(ce, nullptr);
    EXPECT_EQ(ce->location(), "mem.toml:1:5");
    EXPECT_EQ(ce->key(), "x");
    EXPECT_STREQ(e.what(), "mem.toml:1:5: x: must be > 0, got -1");
  }
}

TEST_F(ConfigDocumentTest, QuotedKeysThatCollideWithDottedPathsAreRefused) {
  // Found by fuzz_rig_config: "controller.active" would be silently ignored, "x[" threw a
  // plain std::invalid_argument without a position.
  for (const char* text : {"[controller]\n\"a.b\" = 5\n", "\"x[\" = 1\n", "\"\" = 1\n"}) {
    try {
      (void)ConfigDocument::parse(text, "mem.toml");
      ADD_FAILURE() << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.location().rfind("mem.toml:", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("invalid key"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(error_of([] { (void)ConfigDocument::parse("[controller]\n\"a.b\" = 5\n", "mem.toml"); }),
            "mem.toml:2:1: controller.a.b: invalid key: keys are bare words (letters, digits, '_', '-')");
}

TEST_F(ConfigDocumentTest, UnknownKeyIsAnErrorAtTheKeyWithSuggestion) {
  const auto path = write("rig.toml", "[controller.smc2]\nE = 7\n  EE = 8\n");
  const auto doc = ConfigDocument::load_file(path);
  doc.view("controller.smc2").require<double>("E");
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            path + ":3:3: controller.smc2.EE: unknown key (did you mean 'E'?)");
}

TEST_F(ConfigDocumentTest, SuggestionAlsoComesFromAbsentKeysThatWereAskedFor) {
  const auto doc = ConfigDocument::parse("[observer]\ngian = 2.0\n", "m.toml");
  doc.view("observer").get_or<double>("gain", 1.0);
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            "m.toml:2:1: observer.gian: unknown key (did you mean 'gain'?)");
}

TEST_F(ConfigDocumentTest, FirstUnknownInFileOrderAndCountOfOthers) {
  const auto doc = ConfigDocument::parse("b_unused = 1\n[zzz]\nq = 1\n[a]\nx = 1\n", "m.toml");
  doc.root().table("a").require<int64_t>("x");
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            "m.toml:1:1: b_unused: unknown key (and 1 more unknown keys)");
}

TEST_F(ConfigDocumentTest, WholeUnreadTableIsReportedAtItsHeader) {
  const auto doc = ConfigDocument::parse("x = 1\n[typo_table]\nq = 1\n", "m.toml");
  doc.root().require<int64_t>("x");
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            "m.toml:2:2: typo_table: unknown key");
}

TEST_F(ConfigDocumentTest, WrongTypeNamesExpectedAndActual) {
  const auto doc = ConfigDocument::parse("s = \"7\"\nd = 7.5\nt = [1]\nb = 1\n", "m.toml");
  const auto r = doc.root();
  EXPECT_EQ(error_of([&] { r.require<double>("s"); }),
            "m.toml:1:5: s: expected a number, got a string");
  EXPECT_EQ(error_of([&] { r.get_or<int64_t>("d", 1); }),
            "m.toml:2:5: d: expected an integer, got a floating-point number");
  EXPECT_EQ(error_of([&] { r.table("t"); }), "m.toml:3:5: t: expected a table, got an array");
  EXPECT_EQ(error_of([&] { r.get_or<bool>("b", false); }),
            "m.toml:4:5: b: expected a boolean, got an integer");
  EXPECT_EQ(error_of([&] { r.get_array<double>("b"); }),
            "m.toml:4:5: b: expected an array of numbers, got an integer");
}

TEST_F(ConfigDocumentTest, ArrayElementErrorsAreAtTheElement) {
  const auto doc = ConfigDocument::parse("[g]\np_bar = [14, 10, \"7\"]\nq = [1, -2]\n", "m.toml");
  EXPECT_EQ(error_of([&] { doc.view("g").get_array<double>("p_bar"); }),
            "m.toml:2:18: g.p_bar[2]: expected a number, got a string");
  EXPECT_EQ(error_of([&] { doc.view("g").get_array<double>("q", Range::non_negative()); }),
            "m.toml:3:9: g.q[1]: must be >= 0, got -2");
  EXPECT_EQ(error_of([&] { doc.view("g").get_array<double>("q", {}, 3); }),
            "m.toml:3:5: g.q: must have at least 3 elements, got 2");
}

TEST_F(ConfigDocumentTest, NanIsRejectedEvenWithoutRange) {
  const auto doc = ConfigDocument::parse("x = nan\n", "m.toml");
  EXPECT_EQ(error_of([&] { doc.root().require<double>("x"); }),
            "m.toml:1:5: x: must be a number, got nan");
}

TEST_F(ConfigDocumentTest, MissingRequiredKeyIsReportedAtItsTable) {
  const auto doc = ConfigDocument::parse("a = 1\n\n[controller.smc2]\nh = 0.1\n", "m.toml");
  EXPECT_EQ(error_of([&] { doc.view("controller.smc2").require<double>("E"); }),
            "m.toml:3:1: controller.smc2.E: missing required key");
  EXPECT_EQ(error_of([&] { doc.view("observer"); }),
            "m.toml:1:1: observer: missing required table");
}

TEST_F(ConfigDocumentTest, EnumErrorListsTheAllowedValues) {
  const auto doc = ConfigDocument::parse("type = \"smc3\"\n", "m.toml");
  EXPECT_EQ(error_of([&] { doc.root().get_enum("type", {"pi", "smc1", "smc2"}, "pi"); }),
            "m.toml:1:8: type: must be one of 'pi', 'smc1', 'smc2', got 'smc3'");
}

TEST_F(ConfigDocumentTest, NonMonotonicScheduleFailsAtTheOffendingElement) {
  const auto doc = ConfigDocument::parse(
      "[gain_schedule]\np_bar = [14, 10, 6, 7]\n"
      "[[gain_schedule.points]]\np_bar = 14\n[[gain_schedule.points]]\np_bar = 14\n",
      "m.toml");
  const auto g = doc.view("gain_schedule");
  const auto p = g.get_array<double>("p_bar");
  EXPECT_EQ(error_of([&] {
              require_strictly_monotonic(g, "p_bar", p, Monotonic::Decreasing,
                                         "gain schedule operating points");
            }),
            "m.toml:2:21: gain_schedule.p_bar[3]: gain schedule operating points must be "
            "strictly decreasing: 7 after 6");
  std::vector<double> pts;
  for (const auto& t : g.array_of_tables("points")) pts.push_back(t.require<double>("p_bar"));
  EXPECT_EQ(error_of([&] {
              require_strictly_monotonic(g, "points", pts, Monotonic::Increasing, "points",
                                         "p_bar");
            }),
            "m.toml:6:9: gain_schedule.points[1].p_bar: points must be strictly increasing: "
            "14 after 14");
}

TEST_F(ConfigDocumentTest, MissingFileSaysCannotOpenWithReason) {
  const std::string path = (dir_ / "nope.toml").string();
  EXPECT_EQ(error_of([&] { ConfigDocument::load_file(path); }),
            path + ": cannot open config file: No such file or directory");
}

TEST_F(ConfigDocumentTest, DirectoryIsNotAConfigFile) {
  const std::string path = dir_.string();
  EXPECT_EQ(error_of([&] { ConfigDocument::load_file(path); }),
            path + ": cannot read config file: Is a directory");
}

TEST_F(ConfigDocumentTest, SyntaxErrorHasFileLineColumn) {
  const auto path = write("bad.toml", "a = 1\nb = = 2\n");
  const auto msg = error_of([&] { ConfigDocument::load_file(path); });
  EXPECT_EQ(msg.rfind(path + ":2:5: ", 0), 0u) << msg;
}

TEST_F(ConfigDocumentTest, OverrideReplacesValueAndCreatesTables) {
  auto doc = ConfigDocument::parse(kGoodRig, "m.toml");
  doc.apply_override("controller.smc2.E=9.5");
  doc.apply_override(" controller.type = smc1 ");  // bare word: a string
  doc.apply_override("logging.csv.path=\"/tmp/x.csv\"");
  doc.apply_override("gain_schedule.p_bar=[15, 9]");
  doc.apply_override("controller.smc2.enabled=false");
  const auto r = doc.root();
  EXPECT_DOUBLE_EQ(r.require<double>("controller.smc2.E"), 9.5);
  EXPECT_EQ(r.require<std::string>("controller.type"), "smc1");
  EXPECT_EQ(r.require<std::string>("logging.csv.path"), "/tmp/x.csv");
  EXPECT_EQ(r.get_array<double>("gain_schedule.p_bar"), (std::vector<double>{15, 9}));
  EXPECT_FALSE(r.require<bool>("controller.smc2.enabled"));
  EXPECT_EQ(r.where("controller.smc2.E"), "--set controller.smc2.E");
  EXPECT_EQ(r.where("controller.smc2.h_hat_s"), "m.toml:8:11");  // untouched: file position
}

TEST_F(ConfigDocumentTest, OverrideErrorsAreReportedAtTheOverride) {
  auto doc = ConfigDocument::parse("[controller.smc2]\nE = 7\n", "m.toml");
  doc.apply_override("controller.smc2.E=250");
  EXPECT_EQ(error_of([&] { doc.view("controller.smc2").require<double>("E", {0, 100}); }),
            "--set controller.smc2.E: controller.smc2.E: must be in [0, 100], got 250");
}

TEST_F(ConfigDocumentTest, OverrideOfAnUnknownKeyIsReportedAsUnknown) {
  auto doc = ConfigDocument::parse("[controller.smc2]\nE = 7\n", "m.toml");
  doc.apply_override("controller.smc2.EE=8");
  doc.view("controller.smc2").require<double>("E");
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            "--set controller.smc2.EE: controller.smc2.EE: unknown key (did you mean 'E'?)");
  auto doc2 = ConfigDocument::parse("x = 1\n", "m.toml");
  doc2.apply_override("new.table.k=1");
  doc2.root().require<int64_t>("x");
  EXPECT_EQ(error_of([&] { doc2.check_no_unknown_keys(); }),
            "--set new.table.k: new: unknown key");
}

TEST_F(ConfigDocumentTest, MalformedOverridesAreRejected) {
  auto doc = ConfigDocument::parse("[a]\nb = 1\n", "m.toml");
  EXPECT_EQ(error_of([&] { doc.apply_override("controller.smc2.E"); }),
            "--set: malformed override 'controller.smc2.E': expected dotted.key=value");
  EXPECT_EQ(error_of([&] { doc.apply_override(" =5"); }),
            "--set: malformed override ' =5': empty key");
  EXPECT_EQ(error_of([&] { doc.apply_override("a..b=5"); }),
            "--set a..b: malformed override 'a..b=5': invalid key");
  EXPECT_EQ(error_of([&] { doc.apply_override("a.c="); }),
            "--set a.c: malformed override: empty value (write \"\" for an empty string)");
  EXPECT_EQ(error_of([&] { doc.apply_override("a.b.c=1"); }),
            "--set a.b.c: cannot set: 'a.b' is an integer, not a table");
  const auto msg = error_of([&] { doc.apply_override("a.c=[1,"); });
  EXPECT_EQ(msg.rfind("--set a.c: cannot parse value '[1,': ", 0), 0u) << msg;
  EXPECT_NE(error_of([&] { doc.apply_override("a.c=1\nz = 2"); }).find("cannot parse value"),
            std::string::npos);
}

TEST_F(ConfigDocumentTest, IdentityChangesWithContentAndOverrides) {
  auto a = ConfigDocument::parse("x = 1\n", "rig.toml");
  const auto b = ConfigDocument::parse("x = 2\n", "rig.toml");
  const auto id = a.identity();
  EXPECT_EQ(id.rfind("rig.toml#", 0), 0u);
  EXPECT_EQ(id.size(), std::string("rig.toml#").size() + 16);
  EXPECT_NE(id, b.identity());
  EXPECT_EQ(id, ConfigDocument::parse("x = 1\n", "rig.toml").identity());  // deterministic
  a.apply_override("x=2");
  EXPECT_NE(a.identity(), id);
}

TEST_F(ConfigDocumentTest, HasDoesNotMarkUsed) {
  const auto doc = ConfigDocument::parse("x = 1\n", "m.toml");
  EXPECT_TRUE(doc.root().has("x"));
  EXPECT_FALSE(doc.root().has("y.z"));
  EXPECT_THROW(doc.check_no_unknown_keys(), ConfigError);
}

TEST_F(ConfigDocumentTest, UnreadArrayOfTablesMemberIsUnknown) {
  const auto doc =
      ConfigDocument::parse("[[sections]]\nwidth_m = 3\n[[sections]]\nwidht_m = 3\n", "m.toml");
  for (const auto& s : doc.root().array_of_tables("sections")) s.get_or<double>("width_m", 1.0);
  EXPECT_EQ(error_of([&] { doc.check_no_unknown_keys(); }),
            "m.toml:4:1: sections[1].widht_m: unknown key (did you mean 'width_m'?)");
}

TEST(RangeTest, DescribesItself) {
  EXPECT_EQ(Range::closed(0, 1).describe(), "in [0, 1]");
  EXPECT_EQ(Range::positive().describe(), "> 0");
  EXPECT_EQ(Range::at_least(2.5).describe(), ">= 2.5");
  EXPECT_EQ((Range{0, 1, true, true}).describe(), "in (0, 1)");
  EXPECT_FALSE(Range::positive().contains(0.0));
  EXPECT_TRUE(Range::non_negative().contains(0.0));
}

}  // namespace
}  // namespace spray::daemon
