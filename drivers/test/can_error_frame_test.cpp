#include "spray/can/can_error_frame.hpp"

#include <gtest/gtest.h>

using namespace spray::can;

namespace {
CanFrame err(uint32_t cls, uint8_t ctrl = 0) {
  CanFrame f;
  f.error = true;
  f.id = cls;
  f.dlc = 8;
  f.data[1] = ctrl;
  return f;
}
}  // namespace

TEST(CanErrorFrame, BusOffCountsAndSetsState) {
  CanBusStats s;
  EXPECT_EQ(apply_error_frame(err(can_err::kBusOff), BusState::Active, s), BusState::BusOff);
  EXPECT_EQ(s.bus_off, 1U);
  EXPECT_EQ(s.error_frames, 1U);
}

TEST(CanErrorFrame, ControllerBitsGiveWarningThenPassiveThenActive) {
  CanBusStats s;
  BusState st = BusState::Active;
  st = apply_error_frame(err(can_err::kController, can_err::kCtrlTxWarning), st, s);
  EXPECT_EQ(st, BusState::ErrorWarning);
  st = apply_error_frame(err(can_err::kController, can_err::kCtrlRxPassive), st, s);
  EXPECT_EQ(st, BusState::ErrorPassive);
  EXPECT_EQ(s.error_passive, 1U);
  st = apply_error_frame(err(can_err::kController, can_err::kCtrlActive), st, s);
  EXPECT_EQ(st, BusState::Active);
  EXPECT_EQ(s.controller_errors, 3U);
}

TEST(CanErrorFrame, RestartedLeavesBusOff) {
  CanBusStats s;
  EXPECT_EQ(apply_error_frame(err(can_err::kRestarted), BusState::BusOff, s), BusState::Active);
}

TEST(CanErrorFrame, ProtocolErrorCountsWithoutStateChange) {
  CanBusStats s;
  EXPECT_EQ(apply_error_frame(err(can_err::kProtocol | can_err::kBusError), BusState::ErrorWarning, s),
            BusState::ErrorWarning);
  EXPECT_EQ(s.protocol_errors, 1U);
}

TEST(CanErrorFrame, ControllerOverflowCountsRxOverflow) {
  CanBusStats s;
  (void)apply_error_frame(err(can_err::kController, can_err::kCtrlRxOverflow), BusState::Active, s);
  EXPECT_EQ(s.rx_overflow, 1U);
}

TEST(CanErrorFrame, DataFrameIsIgnored) {
  CanBusStats s;
  CanFrame f;
  f.id = can_err::kBusOff;
  EXPECT_EQ(apply_error_frame(f, BusState::Active, s), BusState::Active);
  EXPECT_EQ(s.error_frames, 0U);
}

TEST(CanErrorFrame, MadeFramesDecodeBackToTheirState) {
  for (BusState st : {BusState::Active, BusState::ErrorWarning, BusState::ErrorPassive, BusState::BusOff}) {
    CanBusStats s;
    const BusState from = st == BusState::Active ? BusState::BusOff : BusState::Active;
    const CanFrame f = make_state_error_frame(st);
    EXPECT_TRUE(f.error);
    EXPECT_FALSE(f.extended);
    EXPECT_EQ(apply_error_frame(f, from, s), st) << static_cast<int>(st);
  }
  EXPECT_FALSE(make_state_error_frame(BusState::Down).error);
}
