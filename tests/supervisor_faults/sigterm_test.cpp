// SIGTERM / SIGINT on a real spray-rigd process (simulated rig, real time): exit 0, a report
// written, and on the bus (--record-can) the last valve command is 0 V with enable off and the
// last section command closes every section, after a run in which the valve was driven and the
// sections were open.
#include <gtest/gtest.h>

#include "source_tree.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/devices/section_valves.hpp"
#include "spray/can/devices/valve_node.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using spray::test::slurp;
using spray::test::source_dir;

pid_t spawn(const std::vector<std::string>& args, const fs::path& out, const fs::path& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) _exit(127);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Waits for the child; kills it and returns nullopt when it does not exit (a hang is a failure,
// the limit is only a guard).
std::optional<int> wait_exit(pid_t pid, std::chrono::seconds guard) {
  const auto until = std::chrono::steady_clock::now() + guard;
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(10ms);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return std::nullopt;
}

void stop_with(int sig) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("spray-sigterm-{}-{}", ::getpid(), sig);
  fs::create_directories(dir);
  const fs::path log = dir / "bus.log", report = dir / "report.json";
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::vector<std::string> args{SPRAY_RIGD_BIN,
                                      "--config", (source_dir() / "config/rig-a.toml").string(),
                                      "--sim", "--time", "real",
                                      "--set", "loop.realtime=false",
                                      "--record-can", log.string(),
                                      "--report", report.string(),
                                      "--quiet"};
  const pid_t pid = spawn(args, out, err);
  ASSERT_GT(pid, 0);
  // Let it spray for a while (the log below proves it did: valve driven, sections open; the
  // daemon's stderr is not line-buffered into a file, so it cannot be watched for readiness).
  std::this_thread::sleep_for(1500ms);
  ASSERT_EQ(::kill(pid, sig), 0);
  const auto status = wait_exit(pid, 20s);
  ASSERT_TRUE(status.has_value()) << "spray-rigd did not exit on signal " << sig;
  ASSERT_TRUE(WIFEXITED(*status)) << "killed by signal " << (WIFSIGNALED(*status) ? WTERMSIG(*status) : 0);
  EXPECT_EQ(WEXITSTATUS(*status), 0) << slurp(err);
  EXPECT_TRUE(fs::exists(report)) << "no report written";
  EXPECT_NE(slurp(out).find("cycles"), std::string::npos) << "no final summary:\n" << slurp(out);

  // The commands on the wire, decoded as the nodes decode them.
  const auto db = spray::can::load_dbc_file(source_dir() / "config/rig-a.dbc");
  spray::can::ValveNodeEmulator valve(db, spray::can::ValveNodeConfig{});
  spray::can::SectionValvesEmulator sections(db, spray::can::SectionValvesConfig{});
  std::optional<spray::can::ValveCommand> last_valve;
  std::optional<uint64_t> last_sections;
  bool driven = false, were_open = false;
  std::size_t frames = 0;
  for (const auto& e : spray::can::CandumpReader::read_all(log)) {
    ++frames;
    if (valve.on_frame(e.frame) == spray::can::DecodeResult::Accepted) {
      last_valve = valve.latest_command();
      if (last_valve && last_valve->enable && last_valve->output != 0.0) driven = true;
    } else if (sections.on_frame(e.frame) == spray::can::DecodeResult::Accepted) {
      last_sections = sections.latest_command();
      if (last_sections && *last_sections == 0xF) were_open = true;
    }
  }
  ASSERT_GT(frames, 100u) << "bus log nearly empty";
  EXPECT_TRUE(driven) << "the valve was never driven before the signal";
  EXPECT_TRUE(were_open) << "the sections were never open before the signal";
  ASSERT_TRUE(last_valve.has_value());
  EXPECT_EQ(last_valve->output, 0.0) << "last valve command not 0 V";
  EXPECT_FALSE(last_valve->enable) << "last valve command still enabled";
  ASSERT_TRUE(last_sections.has_value());
  EXPECT_EQ(*last_sections, 0) << "last section command leaves sections open";
  std::printf("signal %d: exit %d, %zu frames recorded, last valve %.3f V enable %d, last sections 0x%X\n",
              sig, WEXITSTATUS(*status), frames, last_valve->output, last_valve->enable ? 1 : 0,
              static_cast<unsigned>(*last_sections));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(SpraySignals, SigtermStopsMotorClosesSectionsExitsZero) { stop_with(SIGTERM); }
TEST(SpraySignals, SigintStopsMotorClosesSectionsExitsZero) { stop_with(SIGINT); }

}  // namespace
