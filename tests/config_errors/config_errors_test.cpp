// spray-rigd on bad configuration: a non-zero exit before anything runs (no report written) and
// a message that locates the problem as "file:line:col: dotted.key: what is wrong". Each bad file
// is rig-a.toml (with its DBC beside it) with one edit, written into a temp dir.
#include <gtest/gtest.h>

#include "source_tree.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kConfigErrorExit = 2;  // spray_rigd_main.cpp: configuration / settings errors

using spray::test::slurp;
using spray::test::source_dir;

struct Result {
  int exit_code = -1;
  std::string err;
};

class ConfigErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / fmt::format("spray-config-errors-{}-{}", ::getpid(), info->name());
    fs::create_directories(dir_);
    fs::copy_file(source_dir() / "config/rig-a.dbc", dir_ / "rig-a.dbc",
                  fs::copy_options::overwrite_existing);
    base_ = slurp(source_dir() / "config/rig-a.toml");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // spray-rigd with args, stderr captured. Always asks for a report: it must not appear.
  Result rigd(std::vector<std::string> args) {
    const fs::path err = dir_ / "stderr.txt", report = dir_ / "report.json";
    args.insert(args.begin(), SPRAY_RIGD_BIN);
    for (const char* a : {"--sim", "--duration", "0.1", "--quiet", "--report"}) args.push_back(a);
    args.push_back(report.string());
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (!std::freopen("/dev/null", "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) _exit(127);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      _exit(127);
    }
    Result r;
    int status = 0;
    const auto until = std::chrono::steady_clock::now() + 30s;  // a hang guard, not a timing check
    while (::waitpid(pid, &status, WNOHANG) != pid) {
      if (std::chrono::steady_clock::now() > until) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        ADD_FAILURE() << "spray-rigd hung";
        return r;
      }
      std::this_thread::sleep_for(5ms);
    }
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.err = slurp(err);
    EXPECT_FALSE(fs::exists(report)) << "a run started despite the error";
    return r;
  }

  // rig-a.toml with the line that starts with `line_start` replaced by `replacement`; returns the
  // file and the 1-based line number.
  std::pair<fs::path, int> edited(const std::string& name, const std::string& line_start,
                                  const std::string& replacement) {
    std::istringstream in(base_);
    std::string out, line;
    int n = 0, found = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!found && line.rfind(line_start, 0) == 0) {
        line = replacement;
        found = n;
      }
      out += line + "\n";
    }
    EXPECT_NE(found, 0) << "rig-a.toml has no line starting with '" << line_start << "'";
    return {write(name, out), found};
  }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  fs::path dir_;
  std::string base_;
};

// 1-based column of `value` in `line`.
int col_of(const std::string& line, const std::string& value) {
  return static_cast<int>(line.find(value)) + 1;
}

TEST_F(ConfigErrors, ShippedConfigIsAccepted) {  // the harness itself can tell good from bad
  const fs::path p = write("rig-a.toml", base_);
  const Result r = rigd({"--config", p.string(), "--check-config"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST_F(ConfigErrors, UnknownKeyExactLocation) {
  const std::string line = "rate_hz_typo = 1000";
  const auto [p, n] = edited("unknown.toml", "rate_hz = 1000", line);
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  // The exact format: file:line:col: key: message.
  EXPECT_NE(r.err.find(fmt::format("spray-rigd: configuration error: {}:{}:1: loop.rate_hz_typo: unknown key",
                                   p.string(), n)),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, WrongType) {
  const std::string line = "rate_hz = \"fast\"";
  const auto [p, n] = edited("type.toml", "rate_hz = 1000", line);
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:{}: loop.rate_hz: expected a number, got a string",
                                   p.string(), n, col_of(line, "\"fast\""))),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, ValueOutOfRange) {
  const std::string line = "rate_hz = -5";
  const auto [p, n] = edited("range.toml", "rate_hz = 1000", line);
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:{}: loop.rate_hz: must be in [10, 10000], got -5",
                                   p.string(), n, col_of(line, "-5"))),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, SupervisorLimitOutOfRange) {  // a second table, a safety limit
  const std::string line = "hard_limit_bar = 6.0";
  const auto [p, n] = edited("limits.toml", "hard_limit_bar = 6.9", line);
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  // Below the soft limit (6.5): located at the key even though the check spans two keys.
  EXPECT_NE(r.err.find(fmt::format("{}:{}:{}: supervisor.hard_limit_bar:", p.string(), n,
                                   col_of(line, "6.0"))),
            std::string::npos)
      << r.err;
}

// A third opening band whose centre (4.5 bar) comes after 2.0: not strictly decreasing.
TEST_F(ConfigErrors, GainScheduleNotMonotonic) {
  const std::string anchor = "[[controller.gain_scheduled.closing]]";
  const std::size_t at = base_.find(anchor);
  ASSERT_NE(at, std::string::npos);
  const std::string band =
      "[[controller.gain_scheduled.opening]]\np_from_bar = 5.0\np_to_bar = 4.0\nkp = 3.0\nti_s = 4.0\n";
  const int line = static_cast<int>(std::count(base_.begin(), base_.begin() + static_cast<long>(at), '\n')) + 2;
  const fs::path p = write("schedule.toml", base_.substr(0, at) + band + base_.substr(at));
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:14: controller.gain_scheduled.opening[2].p_from_bar: "
                                   "gain schedule operating points must be strictly decreasing",
                                   p.string(), line)),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, TomlSyntaxError) {
  const auto [p, n] = edited("syntax.toml", "rate_hz = 1000", "rate_hz = = 1000");
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:", p.string(), n)), std::string::npos) << r.err;
}

TEST_F(ConfigErrors, MissingFile) {
  const fs::path p = dir_ / "no-such-rig.toml";
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}: cannot open config file: No such file or directory", p.string())),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, MissingDbcNamesTheKey) {  // can.dbc resolves beside the config file
  const fs::path p = write("rig-a.toml", base_);
  fs::remove(dir_ / "rig-a.dbc");
  const Result r = rigd({"--config", p.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  const std::size_t at = base_.find("\ndbc = ");
  ASSERT_NE(at, std::string::npos);
  const int line = static_cast<int>(std::count(base_.begin(), base_.begin() + static_cast<long>(at), '\n')) + 2;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:7: can.dbc: file not found: {}", p.string(), line,
                                   (dir_ / "rig-a.dbc").string())),
            std::string::npos)
      << r.err;
}

TEST_F(ConfigErrors, MalformedSet) {
  const fs::path p = write("rig-a.toml", base_);
  {
    const Result r = rigd({"--config", p.string(), "--set", "loop.rate_hz"});
    EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
    EXPECT_NE(r.err.find("--set: malformed override 'loop.rate_hz': expected dotted.key=value"),
              std::string::npos)
        << r.err;
  }
  {
    const Result r = rigd({"--config", p.string(), "--set", "loop.rate_hz=[1,"});
    EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
    EXPECT_NE(r.err.find("--set loop.rate_hz: cannot parse value '[1,'"), std::string::npos) << r.err;
  }
  {
    const Result r = rigd({"--config", p.string(), "--set", "=5"});
    EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
    EXPECT_NE(r.err.find("--set: malformed override '=5': empty key"), std::string::npos) << r.err;
  }
}

TEST_F(ConfigErrors, SetValuesAreCheckedLikeTheFile) {
  const fs::path p = write("rig-a.toml", base_);
  {
    const Result r = rigd({"--config", p.string(), "--set", "loop.rate_hz=5"});
    EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
    EXPECT_NE(r.err.find("--set loop.rate_hz: loop.rate_hz: must be in [10, 10000], got 5"),
              std::string::npos)
        << r.err;
  }
  {
    const Result r = rigd({"--config", p.string(), "--set", "loop.rate_hzz=5"});
    EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
    EXPECT_NE(r.err.find("--set loop.rate_hzz: loop.rate_hzz: unknown key (did you mean 'rate_hz'?)"),
              std::string::npos)
        << r.err;
  }
}

TEST_F(ConfigErrors, CheckConfigBuildsTheDeviceCodecsAsStartUpDoes) {
  // A message the DBC lacks used to pass --check-config and fail only at start (found by
  // tests/fuzz, fuzz_rig_config with SPRAY_FUZZ_STRICT_START).
  const fs::path p = write("rig-a.toml", base_);
  const Result r = rigd({"--config", p.string(), "--check-config", "--set", "can.pressure.message=Nope"});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find("has no message 'Nope'"), std::string::npos) << r.err;
}

TEST_F(ConfigErrors, MalformedScenarioSyntax) {
  const fs::path cfg = write("rig-a.toml", base_);
  const fs::path scn = write("bad-syntax.toml", "[scenario]\nname = \"x\"\nduration_s = \n");
  const Result r = rigd({"--config", cfg.string(), "--scenario", scn.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:3:14: ", scn.string())), std::string::npos) << r.err;
}

TEST_F(ConfigErrors, ScenarioValueOutOfRange) {
  const fs::path cfg = write("rig-a.toml", base_);
  std::string text = slurp(source_dir() / "config/scenarios/step-rig-a.toml");
  const std::string key = "duration_s = ";
  const std::size_t at = text.find("\n" + key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = text.find('\n', at + 1);
  text = text.substr(0, at + 1) + key + "-3.0" + text.substr(eol);
  const int line = static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')) + 2;
  const fs::path scn = write("bad-range.toml", text);
  const Result r = rigd({"--config", cfg.string(), "--scenario", scn.string()});
  EXPECT_EQ(r.exit_code, kConfigErrorExit) << r.err;
  EXPECT_NE(r.err.find(fmt::format("{}:{}:{}: scenario.duration_s: must lie within (0, 86400], got -3",
                                   scn.string(), line, key.size() + 1)),
            std::string::npos)
      << r.err;
}

}  // namespace
