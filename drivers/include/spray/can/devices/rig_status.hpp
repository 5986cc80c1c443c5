#pragma once
// spray-rigd's own status broadcast (J1939 proprietary B, default 0x18FF2080) for field logs:
// set point, measured pressure, target rate, controller state, fault bits. RT-safe after
// construction.
#include <cstdint>
#include <string>

#include "spray/can/dbc.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

struct RigStatusConfig {
  std::string message = "RigStatus";
  std::string set_point_signal = "PressureSetPoint";
  std::string measured_signal = "PressureMeasured";
  std::string target_rate_signal = "TargetRate";
  std::string state_signal = "ControllerState";
  std::string fault_signal = "FaultBits";
};

struct RigStatus {
  double set_point_bar = 0.0;  // NaN: sent as J1939 "not available"
  double measured_bar = 0.0;
  double target_rate_lpha = 0.0;
  uint8_t controller_state = 0;
  uint16_t fault_bits = 0;
};

class RigStatusCodec {
 public:
  RigStatusCodec(const DbcDatabase& db, const RigStatusConfig& config);
  // Ok, Clamped (a value beyond its DBC range) or NotFinite (a NaN field sent as all ones);
  // out is always written.
  CodecStatus encode(const RigStatus& status, CanFrame& out) const noexcept;
  // Accepted, NotMine, WrongDlc; "not available" fields decode as NaN.
  DecodeResult decode(const CanFrame& frame, RigStatus& out) const noexcept;
  const MessageRef& message() const noexcept { return message_; }

 private:
  MessageRef message_;
  SignalRef set_point_, measured_, target_rate_, state_, fault_;
};

}  // namespace spray::can
