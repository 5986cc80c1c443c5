// Shared device pieces: result names, counters, CANopen NMT heartbeat and node-id re-basing.
#include <stdexcept>

#include "spray/can/devices/canopen.hpp"
#include "spray/can/devices/decode_result.hpp"

namespace spray::can {

const char* to_string(DecodeResult result) noexcept {
  switch (result) {
    case DecodeResult::Accepted: return "accepted";
    case DecodeResult::NotMine: return "not mine";
    case DecodeResult::WrongDlc: return "wrong DLC";
    case DecodeResult::NotFinite: return "not finite";
    case DecodeResult::OutOfRange: return "out of range";
    case DecodeResult::ErrorIndicator: return "error indicator";
    case DecodeResult::NotAvailable: return "not available";
    case DecodeResult::WrongSource: return "wrong source address";
    case DecodeResult::BadDirection: return "bad direction";
    case DecodeResult::MuxMismatch: return "multiplexer mismatch";
  }
  return "?";
}

uint64_t DecodeCounters::rejected() const noexcept {
  uint64_t n = 0;
  for (std::size_t i = 0; i < kDecodeResultCount; ++i) {
    const auto r = static_cast<DecodeResult>(i);
    if (r != DecodeResult::Accepted && r != DecodeResult::NotMine) n += counts_[i];
  }
  return n;
}

const char* to_string(NmtState state) noexcept {
  switch (state) {
    case NmtState::BootUp: return "boot-up";
    case NmtState::Stopped: return "stopped";
    case NmtState::Operational: return "operational";
    case NmtState::PreOperational: return "pre-operational";
    case NmtState::Unknown: return "unknown";
  }
  return "?";
}

MessageRef with_canopen_node(MessageRef message, int node_id, const std::string& what) {
  if (node_id == -1) return message;
  if (node_id < 1 || node_id > 127) {
    throw std::invalid_argument(what + ".node_id must be 1..127 (or -1 to keep the DBC ids), got " +
                                std::to_string(node_id));
  }
  if (message.extended) {
    throw std::invalid_argument(what + ".node_id set, but the DBC message is not an 11-bit CANopen COB-ID");
  }
  message.id = (message.id & 0x780U) | static_cast<uint32_t>(node_id);  // function code | node
  return message;
}

namespace {
void check_timeout(int timeout_ms, const std::string& what) {
  if (timeout_ms <= 0) throw std::invalid_argument(what + ".timeout_ms must be > 0");
}
}  // namespace

HeartbeatMonitor::HeartbeatMonitor(const DbcDatabase& db, const HeartbeatConfig& config, int node_id) {
  if (config.message.empty()) return;
  check_timeout(config.timeout_ms, "heartbeat");
  message_ = with_canopen_node(resolve_message(db, config.message), node_id, "heartbeat");
  state_signal_ = resolve_signal(db, config.message, config.state_signal);
  timeout_ns_ = ms_to_ns(config.timeout_ms);
  enabled_ = true;
}

DecodeResult HeartbeatMonitor::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::Accepted;
  if (!enabled_ || !message_.matches(frame)) {
    r = DecodeResult::NotMine;
  } else if (frame.dlc != message_.dlc) {
    r = DecodeResult::WrongDlc;
  } else {
    const Decoded d = decode(state_signal_, frame);
    switch (d.bits) {
      case 0x00: state_ = NmtState::BootUp; break;
      case 0x04: state_ = NmtState::Stopped; break;
      case 0x05: state_ = NmtState::Operational; break;
      case 0x7F: state_ = NmtState::PreOperational; break;
      default: r = DecodeResult::OutOfRange; break;
    }
    if (r == DecodeResult::Accepted) fresh_.mark(frame.timestamp_ns);
  }
  counters_.count(r);
  return r;
}

HeartbeatEmitter::HeartbeatEmitter(const DbcDatabase& db, const HeartbeatConfig& config, int node_id) {
  if (config.message.empty()) return;
  message_ = with_canopen_node(resolve_message(db, config.message), node_id, "heartbeat");
  state_signal_ = resolve_signal(db, config.message, config.state_signal);
  enabled_ = true;
}

CanFrame HeartbeatEmitter::encode(NmtState state) const noexcept {
  CanFrame f = message_.make_frame();
  if (enabled_) (void)encode_bits(state_signal_, static_cast<uint64_t>(state), f);
  return f;
}

}  // namespace spray::can
