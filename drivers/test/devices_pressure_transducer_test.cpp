#include "spray/can/devices/pressure_transducer.hpp"

#include <gtest/gtest.h>

#include "rig_dbc_test_support.hpp"

namespace spray::can {
namespace {

using test::at;
using test::frame;
using test::kMs;

class PressureTransducerTest : public ::testing::Test {
 protected:
  DbcDatabase rig_a = test::load_rig_dbc("rig-a.dbc");
  DbcDatabase rig_b = test::load_rig_dbc("rig-b.dbc");
  PressureTransducerConfig config;
};

TEST_F(PressureTransducerTest, Real32ProcessValueRoundTrip) {
  PressureTransducerEmulator node(rig_a, config);
  PressureTransducer rx(rig_a, config);
  CanFrame f;
  ASSERT_EQ(node.encode_pdo(3.5, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, 0x190U);
  EXPECT_FALSE(f.extended);
  ASSERT_EQ(f.dlc, 4);
  EXPECT_EQ(f.data[0], 0x00);  // 3.5f = 0x40600000, little endian
  EXPECT_EQ(f.data[2], 0x60);
  EXPECT_EQ(f.data[3], 0x40);
  EXPECT_EQ(rx.on_frame(at(f, 7 * kMs)), DecodeResult::Accepted);
  ASSERT_TRUE(rx.latest().has_value());
  EXPECT_EQ(rx.latest()->pressure_bar, 3.5);
  EXPECT_EQ(rx.latest()->timestamp_ns, 7 * kMs);
}

TEST_F(PressureTransducerTest, Int32WithTwoDecimalDigits) {
  PressureTransducerEmulator node(rig_b, config);
  PressureTransducer rx(rig_b, config);
  CanFrame f;
  ASSERT_EQ(node.encode_pdo(3.5, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (std::array<uint8_t, 8>{0x5E, 0x01, 0, 0, 0, 0, 0, 0}));  // 350
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0x5E, 0x01, 0x00, 0x00})), DecodeResult::Accepted);
  EXPECT_DOUBLE_EQ(rx.latest()->pressure_bar, 3.5);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0x9C, 0xFF, 0xFF, 0xFF})), DecodeResult::Accepted);  // -100
  EXPECT_DOUBLE_EQ(rx.latest()->pressure_bar, -1.0);
}

TEST_F(PressureTransducerTest, WrongDlcIsRejectedAndKeepsTheLastValue) {
  PressureTransducer rx(rig_a, config);
  ASSERT_EQ(rx.on_frame(frame(0x190, false, {0, 0, 0x60, 0x40})), DecodeResult::Accepted);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0, 0, 0x80})), DecodeResult::WrongDlc);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0, 0, 0x80, 0x40, 0, 0, 0, 0})), DecodeResult::WrongDlc);
  EXPECT_EQ(rx.latest()->pressure_bar, 3.5);
  EXPECT_EQ(rx.counters().get(DecodeResult::WrongDlc), 2U);
  EXPECT_EQ(rx.counters().get(DecodeResult::Accepted), 1U);
}

TEST_F(PressureTransducerTest, NanAndInfinityAreRejected) {
  PressureTransducerEmulator node(rig_a, config);
  PressureTransducer rx(rig_a, config);
  EXPECT_EQ(rx.on_frame(node.encode_pdo_bits(0x7FC00000)), DecodeResult::NotFinite);  // NaN
  EXPECT_EQ(rx.on_frame(node.encode_pdo_bits(0x7F800000)), DecodeResult::NotFinite);  // +Inf
  EXPECT_EQ(rx.on_frame(node.encode_pdo_bits(0xFF800000)), DecodeResult::NotFinite);  // -Inf
  EXPECT_FALSE(rx.latest().has_value());
  CanFrame untouched;
  EXPECT_EQ(node.encode_pdo(std::numeric_limits<double>::quiet_NaN(), untouched), CodecStatus::NotFinite);
  EXPECT_EQ(untouched.dlc, 0);
}

TEST_F(PressureTransducerTest, OutOfConfiguredRangeIsRejected) {
  config.min_valid_bar = 0.0;
  config.max_valid_bar = 10.0;
  PressureTransducer rx(rig_b, config);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0xE9, 0x03, 0, 0})), DecodeResult::OutOfRange);  // 10.01 bar
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0xFF, 0xFF, 0xFF, 0xFF})), DecodeResult::OutOfRange);  // -0.01
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0xE8, 0x03, 0, 0})), DecodeResult::Accepted);  // 10.00
}

TEST_F(PressureTransducerTest, ConfiguredErrorCodesAreErrorIndicators) {
  config.error_raw_values = {0x7FFFFFFF, -0x7FFFFFFF - 1};
  config.max_valid_bar = 1e9;
  config.min_valid_bar = -1e9;
  PressureTransducer rx(rig_b, config);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0xFF, 0xFF, 0xFF, 0x7F})), DecodeResult::ErrorIndicator);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0x00, 0x00, 0x00, 0x80})), DecodeResult::ErrorIndicator);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0xFE, 0xFF, 0xFF, 0x7F})), DecodeResult::Accepted);
  config.error_raw_values.assign(5, 0);
  EXPECT_THROW(PressureTransducer(rig_b, config), std::invalid_argument);
}

TEST_F(PressureTransducerTest, OtherFramesAreNotMine) {
  PressureTransducer rx(rig_a, config);
  EXPECT_EQ(rx.on_frame(frame(0x191, false, {0, 0, 0x60, 0x40})), DecodeResult::NotMine);
  EXPECT_EQ(rx.on_frame(frame(0x190, true, {0, 0, 0x60, 0x40})), DecodeResult::NotMine) << "29-bit 0x190";
  CanFrame err = frame(0x190, false, {0, 0, 0x60, 0x40});
  err.error = true;
  EXPECT_EQ(rx.on_frame(err), DecodeResult::NotMine);
  CanFrame rtr = frame(0x190, false, {0, 0, 0x60, 0x40});
  rtr.remote = true;
  EXPECT_EQ(rx.on_frame(rtr), DecodeResult::NotMine) << "a remote request carries no value";
  EXPECT_FALSE(rx.latest().has_value());
}

TEST_F(PressureTransducerTest, StaleAfterConfiguredTime) {
  PressureTransducer rx(rig_a, config);  // 20 ms
  EXPECT_TRUE(rx.is_stale(0)) << "never received";
  EXPECT_EQ(rx.age_ns(0), kNeverNs);
  ASSERT_EQ(rx.on_frame(frame(0x190, false, {0, 0, 0x60, 0x40}, 100 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(rx.age_ns(110 * kMs), 10 * kMs);
  EXPECT_FALSE(rx.is_stale(120 * kMs));
  EXPECT_TRUE(rx.is_stale(121 * kMs));
  EXPECT_TRUE(rx.latest().has_value()) << "stale data is still readable, flagged by is_stale";
}

TEST_F(PressureTransducerTest, HeartbeatTracksNmtState) {
  PressureTransducerEmulator node(rig_a, config);
  PressureTransducer rx(rig_a, config);
  EXPECT_EQ(rx.heartbeat().state(), NmtState::Unknown);
  CanFrame hb = node.encode_heartbeat(NmtState::Operational);
  EXPECT_EQ(hb.id, 0x710U);
  ASSERT_EQ(hb.dlc, 1);
  EXPECT_EQ(hb.data[0], 0x05);
  EXPECT_EQ(rx.on_frame(at(hb, 10 * kMs)), DecodeResult::Accepted);
  EXPECT_TRUE(rx.heartbeat().is_operational(20 * kMs));
  EXPECT_FALSE(rx.heartbeat().is_operational(311 * kMs)) << "heartbeat lost after 300 ms";
  EXPECT_EQ(rx.on_frame(at(node.encode_heartbeat(NmtState::PreOperational), 20 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(rx.heartbeat().state(), NmtState::PreOperational);
  EXPECT_FALSE(rx.heartbeat().is_operational(21 * kMs));
  EXPECT_EQ(rx.on_frame(frame(0x710, false, {0x42})), DecodeResult::OutOfRange);
  EXPECT_EQ(rx.on_frame(frame(0x710, false, {0x05, 0x00})), DecodeResult::WrongDlc);
  EXPECT_EQ(rx.heartbeat().state(), NmtState::PreOperational);
}

TEST_F(PressureTransducerTest, UnitConversionToBar) {
  PressureTransducerConfig kpa = config;
  kpa.unit = PressureUnit::KPa;
  kpa.max_valid_bar = 1000;
  PressureTransducer rx_kpa(rig_a, kpa);
  PressureTransducerEmulator bar_node(rig_a, config);
  CanFrame f;
  ASSERT_EQ(bar_node.encode_pdo(35.0, f), CodecStatus::Ok);  // the signal carries 35
  ASSERT_EQ(rx_kpa.on_frame(f), DecodeResult::Accepted);
  EXPECT_NEAR(rx_kpa.latest()->pressure_bar, 0.35, 1e-9);

  PressureTransducerConfig psi = config;
  psi.unit = PressureUnit::Psi;
  PressureTransducer rx_psi(rig_a, psi);
  ASSERT_EQ(rx_psi.on_frame(f), DecodeResult::Accepted);
  EXPECT_NEAR(rx_psi.latest()->pressure_bar, 35.0 * 0.0689475729, 1e-6);

  PressureTransducerEmulator psi_node(rig_a, psi);  // encodes bar -> psi
  ASSERT_EQ(psi_node.encode_pdo(2.0, f), CodecStatus::Ok);
  ASSERT_EQ(rx_psi.on_frame(f), DecodeResult::Accepted);
  EXPECT_NEAR(rx_psi.latest()->pressure_bar, 2.0, 1e-6);

  EXPECT_EQ(parse_pressure_unit("kPa"), PressureUnit::KPa);
  EXPECT_EQ(parse_pressure_unit("PSI"), PressureUnit::Psi);
  EXPECT_THROW(parse_pressure_unit("furlong"), std::invalid_argument);
  const auto odd = parse_dbc("BO_ 400 P: 4 X\n SG_ V : 0|32@1- (1,0) [0|0] \"inH2O\" X\n", "odd.dbc");
  PressureTransducerConfig c;
  c.pdo_message = "P";
  c.pressure_signal = "V";
  c.heartbeat.message.clear();
  EXPECT_THROW(PressureTransducer(odd, c), std::invalid_argument);
  c.unit = PressureUnit::Bar;
  EXPECT_NO_THROW(PressureTransducer(odd, c));
}

TEST_F(PressureTransducerTest, NodeIdRebasesCobIds) {
  config.node_id = 0x11;
  PressureTransducer rx(rig_a, config);
  EXPECT_EQ(rx.pdo_message().id, 0x191U);
  EXPECT_EQ(rx.heartbeat().message().id, 0x711U);
  EXPECT_EQ(rx.on_frame(frame(0x190, false, {0, 0, 0x60, 0x40})), DecodeResult::NotMine);
  EXPECT_EQ(rx.on_frame(frame(0x191, false, {0, 0, 0x60, 0x40})), DecodeResult::Accepted);
  config.node_id = 128;
  EXPECT_THROW(PressureTransducer(rig_a, config), std::invalid_argument);
}

TEST_F(PressureTransducerTest, ConfigurationErrorsNameTheParameter) {
  config.pdo_message = "NoSuchMessage";
  try {
    PressureTransducer rx(rig_a, config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NoSuchMessage"), std::string::npos);
  }
  config = {};
  config.min_valid_bar = 5;
  config.max_valid_bar = 5;
  EXPECT_THROW(PressureTransducer(rig_a, config), std::invalid_argument);
  config = {};
  config.stale_after_ms = 0;
  EXPECT_THROW(PressureTransducer(rig_a, config), std::invalid_argument);
}

}  // namespace
}  // namespace spray::can
