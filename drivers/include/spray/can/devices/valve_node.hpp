#pragma once
// The regulating-valve motor node (CANopen): command RPDO (signed motor voltage or duty, enable
// bit, alive counter) sent every cycle; status TPDO (actual output, enabled, fault, stopped by
// command timeout, fault code) and NMT heartbeat received. Constructors are configuration time
// (throw std::invalid_argument); on_frame/encode_* are RT-safe.
#include <cstdint>
#include <optional>
#include <string>

#include "spray/can/dbc.hpp"
#include "spray/can/devices/canopen.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

struct ValveNodeConfig {
  int node_id = -1;  // -1: ids as in the DBC; 1..127: COB-IDs re-based on this node
  std::string command_message = "ValveCommand";
  std::string command_signal = "MotorVoltageCommand";  // physical unit as in the DBC (V or %)
  std::string enable_signal = "CommandEnable";
  std::string alive_counter_signal = "CommandAliveCounter";  // empty: none
  std::string status_message = "ValveStatus";
  std::string output_signal = "MotorVoltageActual";
  std::string enabled_signal = "OutputEnabled";
  std::string fault_signal = "ValveFault";
  std::string timeout_signal = "StoppedByCommandTimeout";  // empty: none
  std::string fault_code_signal = "ValveFaultCode";        // empty: none
  std::string status_alive_counter_signal = "StatusAliveCounter";  // echo of the command's; empty: none
  int status_stale_after_ms = 50;
  int command_timeout_ms = 50;  // the node stops the motor after this long without a command
  HeartbeatConfig heartbeat{"ValveHeartbeat", "NmtState", 300};
};

struct ValveCommand {
  double output = 0.0;  // V (or % duty), signed: positive opens
  bool enable = false;
  uint8_t alive_counter = 0;
  int64_t timestamp_ns = 0;
};

struct ValveStatus {
  double output = 0.0;
  bool enabled = false;
  bool fault = false;
  bool stopped_by_timeout = false;
  uint8_t fault_code = 0;
  uint8_t alive_counter = 0;  // echo of the last command's
  int64_t timestamp_ns = 0;
};

// The valve node's messages and signals, resolved once from the DBC. Both ends of the link (the
// controller's ValveNode and the simulator's ValveNodeEmulator) use the same layout.
struct ValveNodeLayout {
  MessageRef command_msg;
  SignalRef command, enable, alive;
  MessageRef status_msg;
  SignalRef output, enabled, fault, timeout, fault_code, status_alive;
  // Throws std::invalid_argument when the DBC lacks a configured message or signal.
  static ValveNodeLayout resolve(const DbcDatabase& db, const ValveNodeConfig& c);
};

class ValveNode {
 public:
  ValveNode(const DbcDatabase& db, const ValveNodeConfig& config);

  // Command frame for this cycle; advances the alive counter. A NaN/Inf output sends 0 with
  // enable off and returns NotFinite; beyond the DBC range it is clamped (Clamped).
  CodecStatus encode_command(double output, bool enable, CanFrame& out) noexcept;
  DecodeResult on_frame(const CanFrame& frame) noexcept;  // status and heartbeat
  std::optional<ValveStatus> latest() const noexcept { return latest_; }
  int64_t age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  bool is_stale(int64_t now_ns) const noexcept { return fresh_.is_stale(now_ns, stale_after_ns_); }
  const HeartbeatMonitor& heartbeat() const noexcept { return heartbeat_; }
  int64_t heartbeat_age_ns(int64_t now_ns) const noexcept { return heartbeat_.age_ns(now_ns); }
  const DecodeCounters& counters() const noexcept { return counters_; }
  uint8_t alive_counter() const noexcept { return alive_; }

 private:
  ValveNodeLayout l_;
  uint8_t alive_ = 0;
  uint64_t alive_mask_ = 0;
  int64_t stale_after_ns_;
  std::optional<ValveStatus> latest_;
  Freshness fresh_;
  HeartbeatMonitor heartbeat_;
  DecodeCounters counters_;
};

// The valve node's side of the bus, for the simulated rig.
class ValveNodeEmulator {
 public:
  ValveNodeEmulator(const DbcDatabase& db, const ValveNodeConfig& config);

  DecodeResult on_frame(const CanFrame& frame) noexcept;  // commands
  std::optional<ValveCommand> latest_command() const noexcept { return last_command_; }
  int64_t command_age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  // True before the first command and when none came within command_timeout_ms.
  bool is_command_timed_out(int64_t now_ns) const noexcept { return fresh_.is_stale(now_ns, timeout_ns_); }
  // Commands whose alive counter was not the previous one + 1 (mod 2^bits).
  uint64_t alive_counter_errors() const noexcept { return alive_errors_; }
  CodecStatus encode_status(const ValveStatus& status, CanFrame& out) const noexcept;
  CanFrame encode_heartbeat(NmtState state) const noexcept { return heartbeat_.encode(state); }
  const DecodeCounters& counters() const noexcept { return counters_; }

 private:
  ValveNodeLayout l_;
  int64_t timeout_ns_;
  std::optional<ValveCommand> last_command_;
  uint64_t alive_errors_ = 0;
  Freshness fresh_;
  HeartbeatEmitter heartbeat_;
  DecodeCounters counters_;
};

}  // namespace spray::can
