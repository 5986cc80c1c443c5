#include "spray/can/devices/ground_speed.hpp"

#include <gtest/gtest.h>

#include "rig_dbc_test_support.hpp"
#include "spray/can/devices/j1939.hpp"

namespace spray::can {
namespace {

using test::at;
using test::frame;
using test::kMs;

constexpr uint32_t kWheel = 0x0CFE48F0;   // PGN 65096, prio 3, SA 0xF0
constexpr uint32_t kGround = 0x0CFE49F0;  // PGN 65097
constexpr uint32_t kSelected = 0x0CF022F0;  // PGN 61474

// Speed bytes 0-1 little endian, bytes 2-6 n/a, byte 7 as given.
CanFrame speed_frame(uint32_t id, uint16_t raw, uint8_t byte7, int64_t t = 0) {
  return frame(id, true, {static_cast<uint8_t>(raw & 0xFF), static_cast<uint8_t>(raw >> 8), 0xFF, 0xFF, 0xFF, 0xFF,
                          0xFF, byte7},
               t);
}

class GroundSpeedTest : public ::testing::Test {
 protected:
  DbcDatabase db = test::load_rig_dbc("rig-a.dbc");
  GroundSpeedConfig config;
};

TEST_F(GroundSpeedTest, EmulatorWritesIso11783Layout) {
  GroundSpeedEmulator tractor(db, config);
  CanFrame f;
  ASSERT_EQ(tractor.encode(SpeedSource::WheelBased, 2.5, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, kWheel);
  EXPECT_TRUE(f.extended);
  ASSERT_EQ(f.dlc, 8);
  // 2500 = 0x09C4; unused bytes 0xFF; direction forward (01) in byte 7 bits 0-1.
  EXPECT_EQ(f.data, (std::array<uint8_t, 8>{0xC4, 0x09, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD}));
  ASSERT_EQ(tractor.encode(SpeedSource::GroundBased, -1.0, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, kGround);
  EXPECT_EQ(f.data[7] & 0x03, 0x00) << "reverse";
  EXPECT_EQ(tractor.encode(SpeedSource::MachineSelected, 100.0, f), CodecStatus::Clamped);
  EXPECT_EQ(f.id, kSelected);
  EXPECT_EQ(f.data[0] | (f.data[1] << 8), 0xFAFF);
}

TEST_F(GroundSpeedTest, DirectionIsByteSevenBitsZeroAndOne) {
  GroundSpeed rx(db, config);
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2500, 0b00000001)), DecodeResult::Accepted);
  EXPECT_EQ(rx.latest_from(SpeedSource::WheelBased)->direction, TravelDirection::Forward);
  EXPECT_DOUBLE_EQ(rx.latest_from(SpeedSource::WheelBased)->speed_mps, 2.5);
  // Bits 6-7 (operator direction reversed) set, bits 0-1 = 00: reverse, speed negative.
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2500, 0b01000000)), DecodeResult::Accepted);
  EXPECT_EQ(rx.latest_from(SpeedSource::WheelBased)->direction, TravelDirection::Reverse);
  EXPECT_DOUBLE_EQ(rx.latest_from(SpeedSource::WheelBased)->speed_mps, -2.5);
  // Bits 2-7 all set do not change a forward direction.
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 1000, 0xFD)), DecodeResult::Accepted);
  EXPECT_EQ(rx.latest_from(SpeedSource::WheelBased)->direction, TravelDirection::Forward);
}

TEST_F(GroundSpeedTest, DirectionErrorAndNotAvailable) {
  GroundSpeed rx(db, config);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 2500, 0xFE)), DecodeResult::BadDirection);  // 0b10
  EXPECT_FALSE(rx.latest_from(SpeedSource::WheelBased).has_value());
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2500, 0xFF)), DecodeResult::Accepted);  // 0b11 n/a
  EXPECT_EQ(rx.latest_from(SpeedSource::WheelBased)->direction, TravelDirection::Unknown);
  EXPECT_DOUBLE_EQ(rx.latest_from(SpeedSource::WheelBased)->speed_mps, 2.5);
  config.require_direction = true;
  GroundSpeed strict(db, config);
  EXPECT_EQ(strict.on_frame(speed_frame(kWheel, 2500, 0xFF)), DecodeResult::BadDirection);
}

TEST_F(GroundSpeedTest, J1939NotAvailableErrorAndReservedRanges) {
  GroundSpeed rx(db, config);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFF00, 1)), DecodeResult::NotAvailable);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFFFF, 1)), DecodeResult::NotAvailable);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFE00, 1)), DecodeResult::ErrorIndicator);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFEFF, 1)), DecodeResult::ErrorIndicator);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFB00, 1)), DecodeResult::OutOfRange);
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFDFF, 1)), DecodeResult::OutOfRange);
  EXPECT_FALSE(rx.latest_from(SpeedSource::WheelBased).has_value());
  EXPECT_EQ(rx.on_frame(speed_frame(kWheel, 0xFAFF, 1)), DecodeResult::Accepted);
  EXPECT_DOUBLE_EQ(rx.latest_from(SpeedSource::WheelBased)->speed_mps, 64.255);
  EXPECT_EQ(rx.counters().get(DecodeResult::NotAvailable), 2U);
  EXPECT_EQ(rx.counters().get(DecodeResult::ErrorIndicator), 2U);
  EXPECT_EQ(rx.counters().rejected(), 6U);
}

TEST_F(GroundSpeedTest, OnlyTheConfiguredSourceAddressIsAccepted) {
  GroundSpeed rx(db, config);
  EXPECT_EQ(rx.on_frame(speed_frame(j1939::with_source_address(kWheel, 0x22), 25000, 1)), DecodeResult::WrongSource);
  EXPECT_FALSE(rx.latest_from(SpeedSource::WheelBased).has_value());
  EXPECT_EQ(rx.on_frame(speed_frame(0x18FE48F0, 2500, 1)), DecodeResult::Accepted) << "priority is not part of the match";

  config.sources[2].source_address = 0x22;
  GroundSpeed other(db, config);
  EXPECT_EQ(other.on_frame(speed_frame(kWheel, 2500, 1)), DecodeResult::WrongSource);
  EXPECT_EQ(other.on_frame(speed_frame(j1939::with_source_address(kWheel, 0x22), 2500, 1)), DecodeResult::Accepted);

  config.sources[2].accept_any_source = true;
  GroundSpeed any(db, config);
  EXPECT_EQ(any.on_frame(speed_frame(j1939::with_source_address(kWheel, 0x99), 2500, 1)), DecodeResult::Accepted);
}

TEST_F(GroundSpeedTest, WrongDlcAndUnknownIds) {
  GroundSpeed rx(db, config);
  CanFrame short_frame = speed_frame(kWheel, 2500, 1);
  short_frame.dlc = 7;
  EXPECT_EQ(rx.on_frame(short_frame), DecodeResult::WrongDlc);
  EXPECT_EQ(rx.on_frame(speed_frame(0x0CFE47F0, 2500, 1)), DecodeResult::NotMine);
  CanFrame std_frame = speed_frame(0x48F, 2500, 1);
  std_frame.extended = false;
  EXPECT_EQ(rx.on_frame(std_frame), DecodeResult::NotMine);
  CanFrame err = speed_frame(kWheel, 2500, 1);
  err.error = true;
  EXPECT_EQ(rx.on_frame(err), DecodeResult::NotMine);
  CanFrame rtr = speed_frame(kWheel, 2500, 1);
  rtr.remote = true;
  EXPECT_EQ(rx.on_frame(rtr), DecodeResult::NotMine);
}

TEST_F(GroundSpeedTest, HighestPriorityFreshSourceWins) {
  GroundSpeed rx(db, config);  // machine-selected, ground-based, wheel-based
  EXPECT_FALSE(rx.latest(0).has_value());
  EXPECT_TRUE(rx.is_stale(0));
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2000, 1, 1000 * kMs)), DecodeResult::Accepted);
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 3000, 1, 1000 * kMs)), DecodeResult::Accepted);
  ASSERT_TRUE(rx.latest(1050 * kMs).has_value());
  EXPECT_EQ(rx.latest(1050 * kMs)->source, SpeedSource::MachineSelected);
  EXPECT_DOUBLE_EQ(rx.latest(1050 * kMs)->speed_mps, 3.0);
  EXPECT_EQ(rx.age_ns(1050 * kMs), 50 * kMs);
  // Wheel keeps coming; machine-selected stops.
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2100, 1, 1200 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(rx.latest(1300 * kMs)->source, SpeedSource::MachineSelected) << "300 ms old is not yet stale";
  EXPECT_EQ(rx.latest(1301 * kMs)->source, SpeedSource::WheelBased);
  EXPECT_DOUBLE_EQ(rx.latest(1301 * kMs)->speed_mps, 2.1);
  EXPECT_FALSE(rx.latest(1501 * kMs).has_value()) << "everything older than 300 ms";
  EXPECT_TRUE(rx.is_stale(1501 * kMs));
  EXPECT_EQ(rx.age_ns(1501 * kMs), kNeverNs);
}

TEST_F(GroundSpeedTest, ASourceThatTurnsInvalidIsWithdrawnAtOnce) {
  GroundSpeed rx(db, config);  // machine-selected, ground-based, wheel-based
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2000, 1, 1000 * kMs)), DecodeResult::Accepted);
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 3000, 1, 1000 * kMs)), DecodeResult::Accepted);
  // The tractor now says "not available": its last good value (10 ms old) is not served.
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 0xFFFF, 1, 1010 * kMs)), DecodeResult::NotAvailable);
  ASSERT_TRUE(rx.latest(1010 * kMs).has_value());
  EXPECT_EQ(rx.latest(1010 * kMs)->source, SpeedSource::WheelBased);
  EXPECT_EQ(rx.latest_from(SpeedSource::MachineSelected)->speed_mps, 3.0) << "kept for diagnostics";
  // A stranger's frame of the same PGN neither withdraws nor restores a source.
  EXPECT_EQ(rx.on_frame(speed_frame(j1939::with_source_address(kWheel, 0x22), 0xFE00, 1, 1020 * kMs)),
            DecodeResult::WrongSource);
  EXPECT_EQ(rx.latest(1020 * kMs)->source, SpeedSource::WheelBased);
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 0xFE00, 1, 1030 * kMs)), DecodeResult::ErrorIndicator);
  EXPECT_FALSE(rx.latest(1030 * kMs).has_value()) << "every source invalid";
  // Valid again: served again from that frame on.
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 3100, 1, 1100 * kMs)), DecodeResult::Accepted);
  EXPECT_DOUBLE_EQ(rx.latest(1100 * kMs)->speed_mps, 3.1);
}

TEST_F(GroundSpeedTest, PriorityOrderIsConfigurable) {
  std::swap(config.sources[0], config.sources[2]);  // wheel first
  GroundSpeed rx(db, config);
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2000, 1, 0)), DecodeResult::Accepted);
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 3000, 1, 0)), DecodeResult::Accepted);
  EXPECT_EQ(rx.latest(10 * kMs)->source, SpeedSource::WheelBased);
  config.sources.resize(1);
  GroundSpeed only_wheel(db, config);
  EXPECT_EQ(only_wheel.on_frame(speed_frame(kSelected, 3000, 1)), DecodeResult::NotMine);
}

// Speed fusion reads each source by itself, with the same validity rules as latest().
TEST_F(GroundSpeedTest, FreshFromServesOneSourceWithItsValidityAndTheSelectedSource) {
  GroundSpeed rx(db, config);
  ASSERT_EQ(rx.on_frame(speed_frame(kWheel, 2100, 1, 1000 * kMs)), DecodeResult::Accepted);
  ASSERT_EQ(rx.on_frame(speed_frame(kGround, 2000, 1, 1000 * kMs)), DecodeResult::Accepted);
  // byte 7: direction forward (bits 0-1), source navigation-based = 2 (bits 2-4)
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 1990, 0x01 | (2 << 2), 1000 * kMs)), DecodeResult::Accepted);
  EXPECT_DOUBLE_EQ(rx.fresh_from(SpeedSource::WheelBased, 1100 * kMs)->speed_mps, 2.1);
  EXPECT_DOUBLE_EQ(rx.fresh_from(SpeedSource::GroundBased, 1100 * kMs)->speed_mps, 2.0);
  EXPECT_EQ(rx.fresh_from(SpeedSource::GroundBased, 1100 * kMs)->selected_source, -1);
  EXPECT_EQ(rx.fresh_from(SpeedSource::MachineSelected, 1100 * kMs)->selected_source, 2);
  // stale after 300 ms; "not available" withdraws it at once
  EXPECT_FALSE(rx.fresh_from(SpeedSource::GroundBased, 1301 * kMs).has_value());
  ASSERT_EQ(rx.on_frame(speed_frame(kGround, 0xFFFF, 1, 1110 * kMs)), DecodeResult::NotAvailable);
  EXPECT_FALSE(rx.fresh_from(SpeedSource::GroundBased, 1110 * kMs).has_value());
  EXPECT_TRUE(rx.fresh_from(SpeedSource::WheelBased, 1110 * kMs).has_value());
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 1990, 0x02 | (2 << 2), 1120 * kMs)), DecodeResult::BadDirection);
  EXPECT_FALSE(rx.fresh_from(SpeedSource::MachineSelected, 1120 * kMs).has_value());
  ASSERT_EQ(rx.on_frame(speed_frame(kSelected, 1990, 0x01 | (7 << 2), 1130 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(rx.fresh_from(SpeedSource::MachineSelected, 1130 * kMs)->selected_source, 7);
  config.sources.resize(1);
  GroundSpeed only_selected(db, config);
  EXPECT_FALSE(only_selected.fresh_from(SpeedSource::WheelBased, 0).has_value());
}

TEST_F(GroundSpeedTest, EmulatorAndDecoderAgree) {
  GroundSpeedEmulator tractor(db, config);
  GroundSpeed rx(db, config);
  for (double v : {0.0, 0.001, 1.234, 12.5, -3.3}) {
    CanFrame f;
    ASSERT_EQ(tractor.encode(SpeedSource::GroundBased, v, f), CodecStatus::Ok);
    ASSERT_EQ(rx.on_frame(f), DecodeResult::Accepted);
    EXPECT_NEAR(rx.latest_from(SpeedSource::GroundBased)->speed_mps, v, 0.0005);
  }
  CanFrame f;
  ASSERT_EQ(tractor.encode_bits(SpeedSource::WheelBased, 0xFE12, 0b01, f), CodecStatus::Ok);
  EXPECT_EQ(rx.on_frame(f), DecodeResult::ErrorIndicator);
  EXPECT_EQ(tractor.encode(SpeedSource::WheelBased, std::numeric_limits<double>::quiet_NaN(), f),
            CodecStatus::NotFinite);
}

TEST_F(GroundSpeedTest, ConfigurationErrors) {
  GroundSpeedConfig c = config;
  c.sources.clear();
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument);
  c = config;
  c.sources[1].source = SpeedSource::MachineSelected;
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument) << "duplicate source";
  c = config;
  c.sources[0].message = "ValveCommand";  // an 11-bit CANopen message
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument);
  c = config;
  c.sources[0].direction_signal = "MachineSelectedSpeedSource";  // 3 bits
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument);
  c = config;
  c.sources[0].source_address = 254;
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument);
  c = config;
  c.stale_after_ms = 0;
  EXPECT_THROW(GroundSpeed(db, c), std::invalid_argument);
}

TEST(J1939, IdentifierFieldsAndRanges) {
  EXPECT_EQ(j1939::pgn(0x0CFE48F0), 65096U);
  EXPECT_EQ(j1939::pgn(0x0CF022F0), 61474U);
  EXPECT_EQ(j1939::pgn(0x18EA2280), 0xEA00U) << "PDU1: destination not in the PGN";
  EXPECT_EQ(j1939::source_address(0x0CFE48F0), 0xF0);
  EXPECT_EQ(j1939::priority(0x0CFE48F0), 3);
  EXPECT_EQ(j1939::classify(0xFAFF, 16), j1939::Range::Valid);
  EXPECT_EQ(j1939::classify(0xFB00, 16), j1939::Range::Reserved);
  EXPECT_EQ(j1939::classify(0xFE00, 16), j1939::Range::Error);
  EXPECT_EQ(j1939::classify(0xFF00, 16), j1939::Range::NotAvailable);
  EXPECT_EQ(j1939::classify(0xFE, 8), j1939::Range::Error);
  EXPECT_EQ(j1939::classify(0xFF, 8), j1939::Range::NotAvailable);
  EXPECT_EQ(j1939::classify(0b10, 2), j1939::Range::Error);
  EXPECT_EQ(j1939::classify(0b11, 2), j1939::Range::NotAvailable);
  EXPECT_EQ(j1939::classify(0b01, 2), j1939::Range::Valid);
  EXPECT_EQ(j1939::classify(0xFEFFFFFF, 32), j1939::Range::Error);
}

}  // namespace
}  // namespace spray::can
