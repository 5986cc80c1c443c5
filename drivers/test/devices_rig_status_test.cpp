#include "spray/can/devices/rig_status.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rig_dbc_test_support.hpp"
#include "spray/can/devices/canopen.hpp"

namespace spray::can {
namespace {

TEST(RigStatus, RoundTripThroughTheBroadcast) {
  const auto db = test::load_rig_dbc("rig-a.dbc");
  RigStatusCodec codec(db, {});
  RigStatus s{3.25, 3.1, 200.0, 2, 0x0A5};
  CanFrame f;
  ASSERT_EQ(codec.encode(s, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, 0x18FF2080U);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.data[0] | (f.data[1] << 8), 3250);
  RigStatus back;
  ASSERT_EQ(codec.decode(f, back), DecodeResult::Accepted);
  EXPECT_DOUBLE_EQ(back.set_point_bar, 3.25);
  EXPECT_NEAR(back.measured_bar, 3.1, 0.0005);
  EXPECT_NEAR(back.target_rate_lpha, 200.0, 0.05);
  EXPECT_EQ(back.controller_state, 2);
  EXPECT_EQ(back.fault_bits, 0x0A5);
}

TEST(RigStatus, NanIsSentAsNotAvailable) {
  const auto db = test::load_rig_dbc("rig-a.dbc");
  RigStatusCodec codec(db, {});
  RigStatus s{std::numeric_limits<double>::quiet_NaN(), -0.2, 200.0, 1, 0};
  CanFrame f;
  EXPECT_EQ(codec.encode(s, f), CodecStatus::NotFinite);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(f.data[1], 0xFF);
  RigStatus back;
  ASSERT_EQ(codec.decode(f, back), DecodeResult::Accepted);
  EXPECT_TRUE(std::isnan(back.set_point_bar));
  EXPECT_EQ(back.measured_bar, 0.0) << "clamped to the DBC minimum";
  f.dlc = 7;
  EXPECT_EQ(codec.decode(f, back), DecodeResult::WrongDlc);
  f.id = 0x18FF2081;
  EXPECT_EQ(codec.decode(f, back), DecodeResult::NotMine);
}

TEST(CanopenNode, NodeIdRebasingKeepsTheFunctionCode) {
  MessageRef m;
  m.id = 0x190;
  EXPECT_EQ(with_canopen_node(m, -1, "x").id, 0x190U);
  EXPECT_EQ(with_canopen_node(m, 0x7F, "x").id, 0x1FFU);
  EXPECT_EQ(with_canopen_node(m, 1, "x").id, 0x181U);
  EXPECT_THROW(with_canopen_node(m, 0, "x"), std::invalid_argument);
  m.extended = true;
  EXPECT_THROW(with_canopen_node(m, 5, "x"), std::invalid_argument);
}

TEST(DecodeResultNames, EveryResultHasAName) {
  for (std::size_t i = 0; i < kDecodeResultCount; ++i) {
    EXPECT_STRNE(to_string(static_cast<DecodeResult>(i)), "?");
  }
  EXPECT_STREQ(to_string(NmtState::PreOperational), "pre-operational");
}

}  // namespace
}  // namespace spray::can
