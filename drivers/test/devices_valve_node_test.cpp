#include "spray/can/devices/valve_node.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "rig_dbc_test_support.hpp"

namespace spray::can {
namespace {

using test::at;
using test::frame;
using test::kMs;

class ValveNodeTest : public ::testing::Test {
 protected:
  DbcDatabase db = test::load_rig_dbc("rig-a.dbc");
  ValveNodeConfig config;
};

TEST_F(ValveNodeTest, CommandLayoutAndAliveCounter) {
  ValveNode valve(db, config);
  CanFrame f;
  ASSERT_EQ(valve.encode_command(3.0, true, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, 0x220U);
  ASSERT_EQ(f.dlc, 4);
  // 3000 mV = 0x0BB8; byte 2: enable bit 0, alive counter bits 4-7.
  EXPECT_EQ(f.data, (std::array<uint8_t, 8>{0xB8, 0x0B, 0x01, 0x00, 0, 0, 0, 0}));
  ASSERT_EQ(valve.encode_command(-2.5, false, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (std::array<uint8_t, 8>{0x3C, 0xF6, 0x10, 0x00, 0, 0, 0, 0}));  // -2500
  for (int i = 0; i < 14; ++i) valve.encode_command(0.0, true, f);
  EXPECT_EQ(f.data[2] >> 4, 15);
  valve.encode_command(0.0, true, f);
  EXPECT_EQ(f.data[2] >> 4, 0) << "4-bit counter wraps";
}

TEST_F(ValveNodeTest, NonFiniteCommandStopsTheMotor) {
  ValveNode valve(db, config);
  CanFrame f;
  EXPECT_EQ(valve.encode_command(std::numeric_limits<double>::quiet_NaN(), true, f), CodecStatus::NotFinite);
  EXPECT_EQ(f.id, 0x220U);
  EXPECT_EQ(f.data[0], 0);
  EXPECT_EQ(f.data[1], 0);
  EXPECT_EQ(f.data[2] & 0x01, 0) << "enable off";
  EXPECT_EQ(valve.encode_command(30.0, true, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0] | (f.data[1] << 8), 24000);
}

TEST_F(ValveNodeTest, EmulatorDecodesCommandsAndCountsAliveGaps) {
  ValveNode valve(db, config);
  ValveNodeEmulator node(db, config);
  CanFrame f;
  EXPECT_TRUE(node.is_command_timed_out(0)) << "no command yet";
  valve.encode_command(5.5, true, f);
  ASSERT_EQ(node.on_frame(at(f, 10 * kMs)), DecodeResult::Accepted);
  ASSERT_TRUE(node.latest_command().has_value());
  EXPECT_DOUBLE_EQ(node.latest_command()->output, 5.5);
  EXPECT_TRUE(node.latest_command()->enable);
  valve.encode_command(1.0, true, f);
  ASSERT_EQ(node.on_frame(at(f, 11 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(node.alive_counter_errors(), 0U);
  valve.encode_command(1.0, true, f);  // lost on the bus
  valve.encode_command(1.0, true, f);
  ASSERT_EQ(node.on_frame(at(f, 13 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(node.alive_counter_errors(), 1U);
  EXPECT_FALSE(node.is_command_timed_out(63 * kMs));
  EXPECT_TRUE(node.is_command_timed_out(64 * kMs)) << "50 ms without a command";
  EXPECT_EQ(node.command_age_ns(20 * kMs), 7 * kMs);
  EXPECT_EQ(node.on_frame(frame(0x220, false, {0, 0, 1})), DecodeResult::WrongDlc);
  EXPECT_EQ(node.on_frame(frame(0x221, false, {0, 0, 1, 0})), DecodeResult::NotMine);
  EXPECT_EQ(node.on_frame(frame(0x220, false, {0xE0, 0x93, 0x01, 0x00})), DecodeResult::OutOfRange)
      << "-27.68 V is beyond the DBC's +-24 V";
}

TEST_F(ValveNodeTest, StatusRoundTripAndStaleness) {
  ValveNode valve(db, config);
  ValveNodeEmulator node(db, config);
  ValveStatus s;
  s.output = -4.25;
  s.enabled = true;
  s.fault = true;
  s.stopped_by_timeout = true;
  s.fault_code = 4;
  s.alive_counter = 9;
  CanFrame f;
  ASSERT_EQ(node.encode_status(s, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, 0x1A0U);
  EXPECT_EQ(f.data[2], 0x97);  // enabled | fault << 1 | timeout << 2 | alive 9 << 4
  EXPECT_EQ(f.data[3], 4);
  EXPECT_TRUE(valve.is_stale(0));
  ASSERT_EQ(valve.on_frame(at(f, 100 * kMs)), DecodeResult::Accepted);
  const auto got = valve.latest();
  ASSERT_TRUE(got.has_value());
  EXPECT_DOUBLE_EQ(got->output, -4.25);
  EXPECT_TRUE(got->enabled);
  EXPECT_TRUE(got->fault);
  EXPECT_TRUE(got->stopped_by_timeout);
  EXPECT_EQ(got->fault_code, 4);
  EXPECT_EQ(got->alive_counter, 9);
  EXPECT_FALSE(valve.is_stale(150 * kMs));
  EXPECT_TRUE(valve.is_stale(151 * kMs));
  EXPECT_EQ(valve.on_frame(frame(0x1A0, false, {0, 0})), DecodeResult::WrongDlc);
  EXPECT_EQ(valve.on_frame(frame(0x1A0, false, {0x00, 0x80, 0, 0})), DecodeResult::OutOfRange);  // -32.768 V
  EXPECT_EQ(valve.counters().get(DecodeResult::Accepted), 1U);
}

TEST_F(ValveNodeTest, HeartbeatAge) {
  ValveNode valve(db, config);
  ValveNodeEmulator node(db, config);
  EXPECT_EQ(valve.heartbeat_age_ns(0), kNeverNs);
  CanFrame hb = node.encode_heartbeat(NmtState::Operational);
  EXPECT_EQ(hb.id, 0x720U);
  ASSERT_EQ(valve.on_frame(at(hb, 5 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(valve.heartbeat_age_ns(105 * kMs), 100 * kMs);
  EXPECT_TRUE(valve.heartbeat().is_operational(105 * kMs));
  EXPECT_EQ(valve.on_frame(frame(0x710, false, {5})), DecodeResult::NotMine) << "the transducer's heartbeat";
}

TEST_F(ValveNodeTest, OptionalSignalsAndConfigErrors) {
  ValveNodeConfig c = config;
  c.alive_counter_signal.clear();
  c.timeout_signal.clear();
  c.heartbeat.message.clear();
  ValveNode valve(db, c);
  CanFrame f;
  valve.encode_command(1.0, true, f);
  valve.encode_command(1.0, true, f);
  EXPECT_EQ(f.data[2], 0x01) << "no counter written";
  EXPECT_FALSE(valve.heartbeat().enabled());
  c = config;
  c.enable_signal = "NoSuchSignal";
  EXPECT_THROW(ValveNode(db, c), std::invalid_argument);
  c = config;
  c.status_stale_after_ms = -1;
  EXPECT_THROW(ValveNode(db, c), std::invalid_argument);
  c = config;
  c.command_timeout_ms = 0;
  EXPECT_THROW(ValveNodeEmulator(db, c), std::invalid_argument);
}

}  // namespace
}  // namespace spray::can
