// Live run on the simulated rig, recorded with --record-can, then replayed with --replay: the
// daemon must send the same valve/section commands and status frames, frame for frame and
// cycle for cycle (same timestamps), because the replay feeds it the same sensor frames in the
// same cycles and the scenario gives it the same operator commands.
//
// First and last cycle: both runs start at t = 0 (the replay starts on the recording's cycle
// grid, daemon_app.cpp) and see the t = 0 sensor frames in the first cycle (the rig steps before
// the loop; the replay delivers frames with timestamp <= now). The live run ends when the
// duration (40 s) is passed, the replay when its clock passes the log's last frame (40.000 s):
// the same cycle in both. Each then sends the safe stop, stamped with the last cycle's time. So
// no frame is exempt from the comparison.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/signal_codec.hpp"
#include "spray/daemon/daemon_app.hpp"

namespace fs = std::filesystem;
using spray::daemon::DaemonOptions;
using spray::daemon::DaemonOutcome;
using spray::daemon::run_daemon;

namespace {

fs::path source_dir() {
  const char* s = std::getenv("SPRAY_SOURCE_DIR");
  return s != nullptr ? fs::path(s) : fs::current_path();
}

class ReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("spray-replay-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);  // kept for a look when something failed
  }

  DaemonOptions options() const {
    DaemonOptions o;
    o.config = (source_dir() / "config/rig-a.toml").string();
    o.scenario = (source_dir() / "config/scenarios/field-pass.toml").string();
    o.quiet = true;
    o.print_summary = false;
    o.stop = &stop_;
    return o;
  }

  fs::path dir_;
  mutable std::atomic<bool> stop_{false};
};

// The frames of a log that this daemon sends (DBC transmitter SprayRigD).
std::vector<spray::can::CanFrame> own_frames(const fs::path& log) {
  const auto db = spray::can::load_dbc_file(source_dir() / "config/rig-a.dbc");
  std::vector<spray::can::MessageRef> own;
  for (const auto& m : db.messages)
    if (m.transmitter == "SprayRigD") own.push_back(spray::can::resolve_message(m));
  std::vector<spray::can::CanFrame> out;
  for (const auto& e : spray::can::CandumpReader::read_all(log))
    for (const auto& m : own)
      if (m.matches(e.frame)) {
        out.push_back(e.frame);
        break;
      }
  return out;
}

std::string describe(const spray::can::CanFrame& f) {
  std::ostringstream s;
  s << "t=" << f.timestamp_ns << " ns id=0x" << std::hex << f.id << " data=";
  for (unsigned i = 0; i < f.dlc; ++i) s << (f.data[i] < 16 ? "0" : "") << unsigned(f.data[i]);
  return s.str();
}

bool same(const spray::can::CanFrame& a, const spray::can::CanFrame& b) {
  return a.timestamp_ns == b.timestamp_ns && a.id == b.id && a.extended == b.extended &&
         a.dlc == b.dlc && a.data == b.data && a.remote == b.remote && a.error == b.error;
}

// Exact equality, reporting the first difference (not a count of "close" frames).
void expect_same_commands(const std::vector<spray::can::CanFrame>& live,
                          const std::vector<spray::can::CanFrame>& replayed) {
  const std::size_t n = std::min(live.size(), replayed.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!same(live[i], replayed[i])) {
      ADD_FAILURE() << "command " << i << " of " << live.size() << " differs: live "
                    << describe(live[i]) << ", replay " << describe(replayed[i]);
      return;
    }
  }
  EXPECT_EQ(live.size(), replayed.size())
      << "first extra: " << describe(live.size() > n ? live[n] : replayed[n]);
}

TEST_F(ReplayTest, ReplayedCommandsEqualTheLiveRunFieldPass) {
  DaemonOptions live = options();
  live.sim = true;
  live.record_can = (dir_ / "live.log").string();
  const DaemonOutcome l = run_daemon(live);
  ASSERT_EQ(l.exit_code, 0);

  // The log is complete: every frame the daemon received or sent is in it.
  std::size_t lines = 0;
  {
    std::ifstream in(live.record_can);
    for (std::string s; std::getline(in, s);) ++lines;
  }
  EXPECT_EQ(lines, l.report["can"]["rx"].get<std::size_t>() + l.report["can"]["tx"].get<std::size_t>());

  DaemonOptions rep = options();
  rep.replay = live.record_can;
  rep.replay_commands = (dir_ / "replay.log").string();
  const DaemonOutcome r = run_daemon(rep);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.report["mode"], "replay");
  EXPECT_EQ(r.report["loop"]["cycles"], l.report["loop"]["cycles"]);
  EXPECT_EQ(r.report["can"]["rx"], l.report["can"]["rx"]);  // every sensor frame delivered
  EXPECT_EQ(r.report["replay"]["frames_sent"], r.report["replay"]["frames_recorded_commands"]);

  const auto live_cmds = own_frames(live.record_can);
  const auto replay_cmds = own_frames(rep.replay_commands);
  // One valve command per cycle (40 s at 1 kHz) at least: the comparison is not vacuous.
  ASSERT_GT(live_cmds.size(), 40000u);
  EXPECT_EQ(live_cmds.front().timestamp_ns, 0);
  EXPECT_EQ(live_cmds.back().timestamp_ns, 40'000'000'000);
  expect_same_commands(live_cmds, replay_cmds);
  EXPECT_EQ(r.report["replay"]["frames_sent"].get<std::size_t>(), replay_cmds.size());
}

// A transducer that goes silent for a second: the supervisor's timeout and recovery depend on
// when frames stop and restart, so the replay must put them in the same cycles to agree.
TEST_F(ReplayTest, ReplayReproducesASensorDropoutAndTheSupervisorsReaction) {
  DaemonOptions live = options();
  live.sim = true;
  live.record_can = (dir_ / "live.log").string();
  live.sim_script = [](double t, spray::sim::SimWorld& w) {
    w.nodes().faults().pressure_silent = t >= 5.0 && t < 6.0;
  };
  const DaemonOutcome l = run_daemon(live);
  ASSERT_EQ(l.exit_code, 0);

  DaemonOptions rep = options();
  rep.replay = live.record_can;
  rep.replay_commands = (dir_ / "replay.log").string();
  const DaemonOutcome r = run_daemon(rep);
  ASSERT_EQ(r.exit_code, 0);

  expect_same_commands(own_frames(live.record_can), own_frames(rep.replay_commands));
  // The fault did something, and the replayed supervisor did the same thing at the same times.
  bool stale_raised = false;
  for (const auto& e : l.events)
    stale_raised |= e.kind == spray::daemon::SupervisorEvent::Kind::FaultRaised &&
                    e.fault == spray::daemon::FaultId::PressureStale && e.t_ns > 5'000'000'000 &&
                    e.t_ns < 6'000'000'000;
  EXPECT_TRUE(stale_raised) << "the dropout raised no pressure_stale fault";
  ASSERT_EQ(l.events.size(), r.events.size());
  for (std::size_t i = 0; i < l.events.size(); ++i) {
    EXPECT_EQ(l.events[i].kind, r.events[i].kind) << "event " << i;
    EXPECT_EQ(l.events[i].t_ns, r.events[i].t_ns) << "event " << i;
    EXPECT_EQ(l.events[i].to, r.events[i].to) << "event " << i;
    EXPECT_EQ(l.events[i].fault, r.events[i].fault) << "event " << i;
  }
  EXPECT_EQ(l.report["supervisor"]["fault_counts"], r.report["supervisor"]["fault_counts"]);
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

TEST_F(ReplayTest, GarbageLineFailsNamingTheFileAndLine) {
  const fs::path log = dir_ / "garbage.log";
  write_file(log,
             "(0000000000.000000) vcan0 190#26061340\n"
             "(0000000000.001000) vcan0 190#26061340\n"
             "this is not a candump line\n"
             "(0000000000.002000) vcan0 190#26061340\n");
  DaemonOptions rep = options();
  rep.replay = log.string();
  try {
    (void)run_daemon(rep);
    FAIL() << "a log with a garbage line was accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(log.string()), std::string::npos) << what;
    EXPECT_NE(what.find("candump line 3"), std::string::npos) << what;
    EXPECT_NE(what.find("this is not a candump line"), std::string::npos) << what;
  }
}

int run_shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The same round trip through the command line, as an operator would run it.
TEST_F(ReplayTest, CommandLineRoundTripAndGarbageError) {
  const std::string bin = SPRAY_RIGD_BIN;
  const std::string cfg = (source_dir() / "config/rig-a.toml").string();
  const std::string scen = (source_dir() / "config/scenarios/field-pass.toml").string();
  const fs::path live = dir_ / "live.log", replay = dir_ / "replay.log";
  ASSERT_EQ(run_shell(bin + " --config " + cfg + " --sim --scenario " + scen + " --record-can " +
                      live.string() + " --quiet > /dev/null"), 0);
  ASSERT_EQ(run_shell(bin + " --config " + cfg + " --replay " + live.string() + " --scenario " +
                      scen + " --replay-commands " + replay.string() + " --quiet > /dev/null"), 0);
  expect_same_commands(own_frames(live), own_frames(replay));

  // Line 5 of a real log broken: exit status non-zero, file and line named on stderr.
  const fs::path bad = dir_ / "bad.log", err = dir_ / "stderr.txt";
  {
    std::ifstream in(live);
    std::ofstream out(bad);
    std::string s;
    for (int i = 1; i <= 10 && std::getline(in, s); ++i) out << (i == 5 ? "(12.5) vcan0 190#zz" : s) << "\n";
  }
  EXPECT_NE(run_shell(bin + " --config " + cfg + " --replay " + bad.string() + " --quiet > /dev/null 2> " +
                      err.string()), 0);
  const std::string msg = read_text(err);
  EXPECT_NE(msg.find(bad.string() + ": candump line 5:"), std::string::npos) << msg;
}

}  // namespace
