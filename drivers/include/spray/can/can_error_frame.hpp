#pragma once
// SocketCAN error frames (classes of linux/can/error.h, carried in CanFrame::id with
// CanFrame::error set) decoded into CanBusStats counters and the controller's BusState.
// VirtualCanBus encodes its fault-hook states as the same frames so both buses agree.
// Pure, no heap, no I/O.
#include <cstdint>

#include "spray/can/can_bus.hpp"
#include "spray/can/can_frame.hpp"

namespace spray::can {

// Error classes (id bits) and controller status bits (data[1]); equal to linux/can/error.h
// (checked by static_assert in the .cpp) so this header needs no Linux include.
namespace can_err {
inline constexpr uint32_t kTxTimeout = 0x001U;
inline constexpr uint32_t kLostArbitration = 0x002U;
inline constexpr uint32_t kController = 0x004U;
inline constexpr uint32_t kProtocol = 0x008U;
inline constexpr uint32_t kTransceiver = 0x010U;
inline constexpr uint32_t kNoAck = 0x020U;
inline constexpr uint32_t kBusOff = 0x040U;
inline constexpr uint32_t kBusError = 0x080U;
inline constexpr uint32_t kRestarted = 0x100U;
inline constexpr uint32_t kAllClasses = 0x1FFFFFFFU;

inline constexpr uint8_t kCtrlRxOverflow = 0x01U;
inline constexpr uint8_t kCtrlTxOverflow = 0x02U;
inline constexpr uint8_t kCtrlRxWarning = 0x04U;
inline constexpr uint8_t kCtrlTxWarning = 0x08U;
inline constexpr uint8_t kCtrlRxPassive = 0x10U;
inline constexpr uint8_t kCtrlTxPassive = 0x20U;
inline constexpr uint8_t kCtrlActive = 0x40U;
}  // namespace can_err

// Counts the frame in `stats` (error_frames, bus_off, error_passive, controller_errors,
// protocol_errors, rx_overflow for controller RX overflow) and returns the new state:
// bus-off -> BusOff; controller passive bits -> ErrorPassive; warning bits -> ErrorWarning;
// "restarted" or "back to active" -> Active; other classes leave the state unchanged.
// A non-error frame returns `current` untouched.
BusState apply_error_frame(const CanFrame& frame, BusState current, CanBusStats& stats);

// The error frame a SocketCAN controller driver emits on entering `state` (Active gives the
// "restarted" frame). Down has no error frame: returns a frame with error == false.
CanFrame make_state_error_frame(BusState state);

}  // namespace spray::can
