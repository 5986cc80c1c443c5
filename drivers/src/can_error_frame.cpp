#include "spray/can/can_error_frame.hpp"

#include <linux/can.h>
#include <linux/can/error.h>

namespace spray::can {

static_assert(can_err::kController == CAN_ERR_CRTL && can_err::kProtocol == CAN_ERR_PROT &&
              can_err::kBusOff == CAN_ERR_BUSOFF && can_err::kRestarted == CAN_ERR_RESTARTED &&
              can_err::kBusError == CAN_ERR_BUSERROR && can_err::kNoAck == CAN_ERR_ACK &&
              can_err::kTxTimeout == CAN_ERR_TX_TIMEOUT && can_err::kTransceiver == CAN_ERR_TRX &&
              can_err::kLostArbitration == CAN_ERR_LOSTARB && can_err::kAllClasses == CAN_ERR_MASK);
static_assert(can_err::kCtrlRxWarning == CAN_ERR_CRTL_RX_WARNING &&
              can_err::kCtrlTxWarning == CAN_ERR_CRTL_TX_WARNING &&
              can_err::kCtrlRxPassive == CAN_ERR_CRTL_RX_PASSIVE &&
              can_err::kCtrlTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
              can_err::kCtrlActive == CAN_ERR_CRTL_ACTIVE &&
              can_err::kCtrlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW &&
              can_err::kCtrlTxOverflow == CAN_ERR_CRTL_TX_OVERFLOW);

BusState apply_error_frame(const CanFrame& frame, BusState current, CanBusStats& stats) {
  if (!frame.error) {
    return current;
  }
  ++stats.error_frames;
  BusState next = current;
  const uint32_t cls = frame.id;
  if ((cls & can_err::kRestarted) != 0U) {
    next = BusState::Active;
  }
  if ((cls & can_err::kController) != 0U) {
    ++stats.controller_errors;
    const uint8_t ctrl = frame.data[1];
    if ((ctrl & (can_err::kCtrlRxOverflow | can_err::kCtrlTxOverflow)) != 0U) {
      ++stats.rx_overflow;
    }
    if ((ctrl & (can_err::kCtrlRxPassive | can_err::kCtrlTxPassive)) != 0U) {
      ++stats.error_passive;
      next = BusState::ErrorPassive;
    } else if ((ctrl & (can_err::kCtrlRxWarning | can_err::kCtrlTxWarning)) != 0U) {
      next = BusState::ErrorWarning;
    } else if ((ctrl & can_err::kCtrlActive) != 0U) {
      next = BusState::Active;
    }
  }
  if ((cls & can_err::kProtocol) != 0U) {
    ++stats.protocol_errors;
  }
  if ((cls & can_err::kBusOff) != 0U) {
    ++stats.bus_off;
    next = BusState::BusOff;
  }
  return next;
}

CanFrame make_state_error_frame(BusState state) {
  CanFrame f;
  f.error = true;
  // As SocketCAN delivers it: CAN_ERR_FLAG without CAN_EFF_FLAG, so extended stays false.
  f.dlc = CAN_ERR_DLC;
  switch (state) {
    case BusState::Active:
      f.id = can_err::kRestarted | can_err::kController;
      f.data[1] = can_err::kCtrlActive;
      break;
    case BusState::ErrorWarning:
      f.id = can_err::kController;
      f.data[1] = can_err::kCtrlRxWarning | can_err::kCtrlTxWarning;
      break;
    case BusState::ErrorPassive:
      f.id = can_err::kController;
      f.data[1] = can_err::kCtrlRxPassive | can_err::kCtrlTxPassive;
      break;
    case BusState::BusOff:
      f.id = can_err::kBusOff;
      break;
    case BusState::Down:
      f = CanFrame{};
      break;
  }
  return f;
}

}  // namespace spray::can
