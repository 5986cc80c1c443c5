// RigIo on an in-process bus: what the loop sees of valid, invalid and missing frames, and what
// it sends.
#include "spray/daemon/rig_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/signal_codec.hpp"
#include "spray/can/virtual_can_bus.hpp"

namespace spray::daemon {
namespace {

std::string repo(const char* rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/" + rel;
}

class RigIoTest : public ::testing::Test {
 protected:
  can::DbcDatabase db = can::load_dbc_file(repo("config/rig-a.dbc"));
  can::VirtualCanBus hub{256};
  can::VirtualCanEndpoint& daemon_end = hub.endpoint("daemon");
  can::VirtualCanEndpoint& rig_end = hub.endpoint("rig");
  RigIoConfig cfg{};
  can::PressureTransducerEmulator transducer{db, cfg.pressure};
  can::GroundSpeedEmulator speed_ecu{db, cfg.speed};

  void send_pressure(double bar, int64_t t) {
    hub.set_time_ns(t);
    can::CanFrame f{};
    transducer.encode_pdo(bar, f);
    rig_end.send(f);
  }
};

TEST_F(RigIoTest, ValidPressureFrameIsNewAndFresh) {
  RigIo io(db, cfg, daemon_end);
  send_pressure(3.25, 1'000'000);
  const RigInputs& in = io.poll(1'000'000);
  EXPECT_TRUE(in.pressure_new);
  EXPECT_TRUE(in.pressure_valid);
  EXPECT_NEAR(in.pressure_bar, 3.25, 1e-6);
  EXPECT_EQ(in.pressure_age_ns, 0);
  // Next cycle without a frame: not new, ages by one period.
  const RigInputs& in2 = io.poll(2'000'000);
  EXPECT_FALSE(in2.pressure_new);
  EXPECT_EQ(in2.pressure_age_ns, 1'000'000);
}

TEST_F(RigIoTest, NanPressureIsAFreshButInvalidFrame) {
  RigIo io(db, cfg, daemon_end);
  send_pressure(2.0, 1'000'000);
  io.poll(1'000'000);
  hub.set_time_ns(2'000'000);
  rig_end.send(transducer.encode_pdo_bits(0x7FC00000u));  // REAL32 NaN
  const RigInputs& in = io.poll(2'000'000);
  EXPECT_FALSE(in.pressure_new);
  EXPECT_FALSE(in.pressure_valid);
  EXPECT_EQ(in.pressure_age_ns, 0);            // a frame did arrive
  EXPECT_NEAR(in.pressure_bar, 2.0, 1e-6);     // the last valid value is kept
  EXPECT_GE(io.decode_rejects(), 1u);
}

TEST_F(RigIoTest, NothingReceivedIsNeverAged) {
  RigIo io(db, cfg, daemon_end);
  const RigInputs& in = io.poll(5'000'000);
  EXPECT_FALSE(in.pressure_valid);
  EXPECT_EQ(in.pressure_age_ns, can::kNeverNs);
  EXPECT_FALSE(in.speed.has_value());
}

TEST_F(RigIoTest, SpeedFromTheTractorEcu) {
  RigIo io(db, cfg, daemon_end);
  hub.set_time_ns(1'000'000);
  can::CanFrame f{};
  speed_ecu.encode(can::SpeedSource::WheelBased, 2.0, f);
  rig_end.send(f);
  const RigInputs& in = io.poll(1'000'000);
  ASSERT_TRUE(in.speed.has_value());
  EXPECT_NEAR(in.speed->speed_mps, 2.0, 1e-3);
  EXPECT_TRUE(in.speed_valid);
}

TEST_F(RigIoTest, UnknownIdsAreCountedNotDecoded) {
  RigIo io(db, cfg, daemon_end);
  can::CanFrame f{};
  f.id = 0x555;
  f.dlc = 2;
  rig_end.send(f);
  io.poll(0);
  EXPECT_EQ(io.unknown_frames(), 1u);
}

TEST_F(RigIoTest, SendsValveCommandAndSectionsOnChange) {
  RigIo io(db, cfg, daemon_end);
  can::ValveNodeEmulator valve(db, cfg.valve);
  io.send_valve(-4.5, true);
  io.send_sections(0b0101, 0);
  io.send_sections(0b0101, 1'000'000);  // unchanged and not due: not sent again
  std::array<can::CanFrame, 8> rx{};
  const std::size_t n = rig_end.receive(rx);
  ASSERT_EQ(n, 2u);
  EXPECT_EQ(valve.on_frame(rx[0]), can::DecodeResult::Accepted);
  EXPECT_NEAR(valve.latest_command()->output, -4.5, 1e-3);
  EXPECT_TRUE(valve.latest_command()->enable);
}

TEST_F(RigIoTest, NonFiniteValveCommandGoesOutAsStop) {
  RigIo io(db, cfg, daemon_end);
  can::ValveNodeEmulator valve(db, cfg.valve);
  io.send_valve(std::nan(""), true);
  std::array<can::CanFrame, 4> rx{};
  ASSERT_EQ(rig_end.receive(rx), 1u);
  ASSERT_EQ(valve.on_frame(rx[0]), can::DecodeResult::Accepted);
  EXPECT_EQ(valve.latest_command()->output, 0.0);
  EXPECT_FALSE(valve.latest_command()->enable);
}

TEST_F(RigIoTest, SensorToCommandLatencyIsOneSamplePerNewPressureFrame) {
  RigIo io(db, cfg, daemon_end);
  SimulatedClock clock(0);
  io.set_latency_clock(&clock);
  io.send_valve(1.0, true);  // no pressure yet: nothing to measure
  EXPECT_EQ(io.sensor_to_command().count(), 0u);
  send_pressure(3.0, 1'000'000);           // stamped 1 ms by the bus
  clock.sleep_until(1'250'000);
  io.poll(1'250'000);
  clock.sleep_until(1'400'000);
  io.send_valve(1.0, true);                // commanded 0.4 ms after the frame was received
  io.send_valve(1.0, true);                // the same sample again: not a second measurement
  io.poll(2'000'000);                      // no new frame this cycle
  io.send_valve(1.0, true);
  ASSERT_EQ(io.sensor_to_command().count(), 1u);
  EXPECT_EQ(io.sensor_to_command().max_ns(), 400'000);
}

TEST_F(RigIoTest, NoLatencyRecordedWithoutAClockOrWhenTheCommandIsNotSent) {
  RigIo io(db, cfg, daemon_end);
  send_pressure(3.0, 1'000'000);
  io.poll(1'000'000);
  io.send_valve(1.0, true);  // no clock set (spray-tune, tests): nothing recorded
  EXPECT_EQ(io.sensor_to_command().count(), 0u);
  SimulatedClock clock(2'000'000);
  io.set_latency_clock(&clock);
  send_pressure(3.0, 2'000'000);
  io.poll(2'000'000);
  hub.set_link_down(true);  // the command never reaches the bus
  io.send_valve(1.0, true);
  EXPECT_EQ(io.sensor_to_command().count(), 0u);
}

}  // namespace
}  // namespace spray::daemon
