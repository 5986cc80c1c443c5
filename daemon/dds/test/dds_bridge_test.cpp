// Real Cyclone participants on loopback: bridge (daemon side) and client (operator side).
#include "spray/dds/dds_bridge.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <optional>
#include <thread>
#include <vector>

#include "dds_test_domain.hpp"
#include "spray/dds/dds_client.hpp"
#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

using namespace std::chrono_literals;

class DdsBridgeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    settings_.enabled = true;
    settings_.domain_id = test::use_loopback_and_private_domain();
    settings_.rig_id = "rig-test";
    settings_.config_identity = "config/rig-a.toml#1234abcd";
    settings_.version = "0.1.0";
  }
  DdsClient::Options client_options(bool commands = false) const {
    DdsClient::Options o;
    o.domain_id = settings_.domain_id;
    o.rig_id = "";
    o.commands = commands;
    return o;
  }
  // Waits (bounded) until pred() holds, polling the client; a test fails if it never does.
  template <typename Pred>
  static bool eventually(Pred pred, std::chrono::milliseconds limit = 5000ms) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      if (pred()) return true;
      std::this_thread::sleep_for(5ms);
    }
    return pred();
  }
  DdsSettings settings_;
};

StatusSnapshot snapshot(double target) {
  StatusSnapshot s;
  s.state = 1;
  s.target_rate_lpha = target;
  s.cycles = 4242;
  s.controller = {'s', 'm', 'c', '2'};
  return s;
}

TEST_F(DdsBridgeTest, LateJoiningReaderGetsTheLastStatus) {
  DdsBridge bridge(settings_);
  ASSERT_TRUE(bridge.publish_status(snapshot(150)));
  ASSERT_TRUE(bridge.publish_status(snapshot(250)));  // keep-last 1: only this one is kept
  std::this_thread::sleep_for(200ms);

  DdsClient late(client_options());  // created after both writes
  std::optional<spray_rig_Status> got;
  ASSERT_TRUE(eventually([&] {
    late.wait_for_data(50ms);
    if (auto s = late.take_status()) got = s;
    return got.has_value();
  }));
  EXPECT_STREQ(got->rig_id, "rig-test");
  EXPECT_EQ(got->target_rate_lpha, 250);
  EXPECT_EQ(got->cycles, 4242u);
  EXPECT_STREQ(got->state_name, "spraying");
  EXPECT_STREQ(got->controller, "smc2");
  EXPECT_STREQ(got->config_identity, "config/rig-a.toml#1234abcd");
  EXPECT_STREQ(got->version, "0.1.0");
  EXPECT_EQ(bridge.counters().status_written, 2u);
}

TEST_F(DdsBridgeTest, TelemetryAt100HzArrivesInOrder) {
  DdsBridge bridge(settings_);
  DdsClient client(client_options());
  ASSERT_TRUE(eventually([&] { return bridge.telemetry_readers() > 0; }));
  std::this_thread::sleep_for(100ms);  // let the reader also match the writer

  constexpr int kSamples = 100;  // 1 s at 100 Hz
  std::vector<spray_rig_Telemetry> got, batch;
  for (int i = 0; i < kSamples; ++i) {
    TelemetrySample s;
    s.t_ns = int64_t{i} * 10'000'000;
    s.p_filt_bar = 0.01 * i;
    ASSERT_TRUE(bridge.publish_telemetry(s));
    std::this_thread::sleep_for(10ms);
    client.take_telemetry(batch);
    got.insert(got.end(), batch.begin(), batch.end());
  }
  eventually([&] {
    client.take_telemetry(batch);
    got.insert(got.end(), batch.begin(), batch.end());
    return got.size() >= kSamples;
  }, 1000ms);
  EXPECT_EQ(bridge.counters().telemetry_written, static_cast<uint64_t>(kSamples));
  EXPECT_EQ(bridge.counters().telemetry_thinned, 0u);
  // Best-effort on loopback: nothing is lost in practice; allow a couple of drops anyway.
  EXPECT_GE(got.size(), static_cast<std::size_t>(kSamples - 2));
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i].t_ns, got[i - 1].t_ns);
  ASSERT_FALSE(got.empty());
  EXPECT_STREQ(got.back().rig_id, "rig-test");
}

TEST_F(DdsBridgeTest, TelemetryIsThinnedToTheConfiguredRateByLoopTime) {
  settings_.telemetry_rate_hz = 100;
  DdsBridge bridge(settings_);
  // 1 kHz of loop samples over 10 s of loop time: one per 10 ms window (the window edges give
  // at most one extra).
  for (int i = 0; i < 10'000; ++i) {
    TelemetrySample s;
    s.t_ns = int64_t{i} * 1'000'000;
    ASSERT_TRUE(bridge.publish_telemetry(s));
  }
  EXPECT_GE(bridge.counters().telemetry_written, 1000u);
  EXPECT_LE(bridge.counters().telemetry_written, 1001u);
  EXPECT_EQ(bridge.counters().telemetry_written + bridge.counters().telemetry_thinned, 10'000u);
  // Loop time restarting (a new simulation) is published again at once.
  const auto before = bridge.counters().telemetry_written;
  TelemetrySample s;
  s.t_ns = 0;
  bridge.publish_telemetry(s);
  EXPECT_EQ(bridge.counters().telemetry_written, before + 1);
}

TEST_F(DdsBridgeTest, JitteredSamplesAtTheRateAreAllPublished) {
  settings_.telemetry_rate_hz = 100;
  DdsBridge bridge(settings_);
  // Wake-up latency makes loop times late by 0-2 ms, in any order: none may be thinned.
  const int64_t late_ns[] = {2'000'000, 0, 1'500'000, 100'000, 0, 2'000'000, 0};
  for (int i = 0; i < 700; ++i) {
    TelemetrySample s;
    s.t_ns = int64_t{i} * 10'000'000 + late_ns[i % 7];
    ASSERT_TRUE(bridge.publish_telemetry(s));
  }
  EXPECT_EQ(bridge.counters().telemetry_written, 700u);
  EXPECT_EQ(bridge.counters().telemetry_thinned, 0u);
}

TEST_F(DdsBridgeTest, CommandsReachTheBridgeOnlyWhenEnabledAndForThisRig) {
  settings_.commands_enabled = true;
  DdsBridge bridge(settings_);
  DdsClient client(client_options(true));
  spray_rig_Command c{};
  c.sequence_no = 77;
  c.kind = spray_rig_TARGET_RATE;
  c.value = 250;
  ASSERT_TRUE(client.send_command(c));  // maybe before discovery: transient-local covers it

  std::vector<OperatorCommand> got;
  ASSERT_TRUE(eventually([&] { return bridge.take_commands(got) > 0 || !got.empty(); }));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].sequence, 77u);
  EXPECT_EQ(got[0].kind, OperatorCommand::Kind::TargetRate);
  EXPECT_EQ(got[0].value, 250);

  DdsClient::Options other = client_options(true);
  other.rig_id = "rig-other";
  DdsClient other_client(other);
  c.sequence_no = 78;
  ASSERT_TRUE(other_client.send_command(c));
  ASSERT_TRUE(eventually([&] { bridge.take_commands(got); return bridge.counters().commands_other_rig > 0; }));
  EXPECT_EQ(got.size(), 1u);  // not taken: addressed to another rig
}

// The io thread sleeps in wait_for_commands between drains: a command must end the wait, and
// with nothing to take the wait must last (not return at once, which would make a poller).
TEST_F(DdsBridgeTest, WaitForCommandsEndsWhenACommandArrivesAndOnlyThen) {
  settings_.commands_enabled = true;
  DdsBridge bridge(settings_);
  DdsClient client(client_options(true));
  ASSERT_TRUE(eventually([&] { return client.command_readers() > 0; }));
  std::vector<OperatorCommand> got;
  bridge.take_commands(got);
  ASSERT_TRUE(got.empty());
  // Nothing to take: the whole timeout is slept (a wait never ends early on its own; load can
  // only make it longer), and no error.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(bridge.wait_for_commands(int64_t{50'000'000}));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 45ms);
  bridge.take_commands(got);
  EXPECT_TRUE(got.empty());
  spray_rig_Command c{};
  c.sequence_no = 91;
  c.kind = spray_rig_TARGET_RATE;
  c.value = 240;
  ASSERT_TRUE(client.send_command(c));
  // A 20 s wait that the command cuts short (a broken wait would run the whole 20 s).
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(bridge.wait_for_commands(int64_t{20'000'000'000}));
  EXPECT_LT(std::chrono::steady_clock::now() - t1, 10s);
  ASSERT_TRUE(eventually([&] { return bridge.take_commands(got) > 0 || !got.empty(); }));
  EXPECT_EQ(got[0].sequence, 91u);
  settings_.commands_enabled = false;
  DdsBridge no_reader(settings_);
  EXPECT_FALSE(no_reader.wait_for_commands(int64_t{1'000'000'000}));  // at once: caller sleeps
}

TEST_F(DdsBridgeTest, NoCommandReaderWhenCommandsDisabled) {
  settings_.commands_enabled = false;
  DdsBridge bridge(settings_);
  DdsClient client(client_options(true));
  spray_rig_Command c{};
  c.sequence_no = 1;
  ASSERT_TRUE(client.send_command(c));
  std::this_thread::sleep_for(300ms);
  std::vector<OperatorCommand> got;
  EXPECT_EQ(bridge.take_commands(got), 0u);
  EXPECT_EQ(client.command_readers(), 0u);
}

TEST_F(DdsBridgeTest, ExplicitLoopbackInterfaceWorksWithoutEnvironment) {
  unsetenv("CYCLONEDDS_URI");
  settings_.network_interface = "lo";
  DdsBridge bridge(settings_);
  DdsClient::Options o = client_options();
  o.network_interface = "lo";
  DdsClient client(o);
  ASSERT_TRUE(bridge.publish_status(snapshot(300)));
  std::optional<spray_rig_Status> got;
  ASSERT_TRUE(eventually([&] {
    client.wait_for_data(50ms);
    if (auto s = client.take_status()) got = s;
    return got.has_value();
  }));
  EXPECT_EQ(got->target_rate_lpha, 300);
}

TEST_F(DdsBridgeTest, BadSettingsThrowBeforeTouchingDds) {
  settings_.telemetry_rate_hz = -1;
  EXPECT_THROW(DdsBridge{settings_}, std::invalid_argument);
}

}  // namespace
}  // namespace spray::daemon
