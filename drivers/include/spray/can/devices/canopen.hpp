#pragma once
// CANopen pieces shared by the rig's nodes: NMT states, COB-ID re-basing on a node id, and the
// heartbeat (0x700 + node) as a DBC message. Constructors are configuration time (throw
// std::invalid_argument); on_frame/encode are RT-safe.
#include <cstdint>
#include <string>

#include "spray/can/can_frame.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

enum class NmtState : uint8_t {
  BootUp = 0x00,
  Stopped = 0x04,
  Operational = 0x05,
  PreOperational = 0x7F,
  Unknown = 0xFF,  // no heartbeat yet
};
const char* to_string(NmtState state) noexcept;

// -1 keeps the DBC id; 1..127 replaces the node part of an 11-bit COB-ID (function code kept),
// so one DBC serves a node configured at another id. Throws std::invalid_argument otherwise.
MessageRef with_canopen_node(MessageRef message, int node_id, const std::string& what);

struct HeartbeatConfig {
  std::string message;                  // DBC message name; empty: no heartbeat expected
  std::string state_signal = "NmtState";
  int timeout_ms = 300;                 // 3 x the 100 ms producer time (CiA 301 consumer practice)
};

class HeartbeatMonitor {
 public:
  HeartbeatMonitor() = default;  // disabled: every frame is NotMine
  HeartbeatMonitor(const DbcDatabase& db, const HeartbeatConfig& config, int node_id = -1);

  bool enabled() const noexcept { return enabled_; }
  const MessageRef& message() const noexcept { return message_; }
  DecodeResult on_frame(const CanFrame& frame) noexcept;
  NmtState state() const noexcept { return state_; }
  // Operational and heard from within the timeout.
  bool is_operational(int64_t now_ns) const noexcept {
    return state_ == NmtState::Operational && !is_stale(now_ns);
  }
  int64_t age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  bool is_stale(int64_t now_ns) const noexcept { return fresh_.is_stale(now_ns, timeout_ns_); }
  const DecodeCounters& counters() const noexcept { return counters_; }

 private:
  bool enabled_ = false;
  MessageRef message_;
  SignalRef state_signal_;
  int64_t timeout_ns_ = 0;
  NmtState state_ = NmtState::Unknown;
  Freshness fresh_;
  DecodeCounters counters_;
};

// The producer side (simulated nodes).
class HeartbeatEmitter {
 public:
  HeartbeatEmitter() = default;
  HeartbeatEmitter(const DbcDatabase& db, const HeartbeatConfig& config, int node_id = -1);
  bool enabled() const noexcept { return enabled_; }
  CanFrame encode(NmtState state) const noexcept;

 private:
  bool enabled_ = false;
  MessageRef message_;
  SignalRef state_signal_;
};

}  // namespace spray::can
