#include "spray/can/devices/valve_node.hpp"

#include <cmath>
#include <stdexcept>

namespace spray::can {
namespace {

SignalRef optional_signal(const DbcDatabase& db, const std::string& message, const std::string& signal) {
  return signal.empty() ? SignalRef{} : resolve_signal(db, message, signal);
}

MessageRef node_message(const DbcDatabase& db, const std::string& name, int node_id) {
  return with_canopen_node(resolve_message(db, name), node_id, "valve_node");
}

bool flag(const SignalRef& s, const CanFrame& f) noexcept { return s.valid() && decode(s, f).bits != 0; }
uint8_t byte_of(const SignalRef& s, const CanFrame& f) noexcept {
  return s.valid() ? static_cast<uint8_t>(decode(s, f).bits) : 0;
}
bool out_of_range(const SignalRef& s, double v) noexcept { return s.has_range && (v < s.minimum || v > s.maximum); }

// The checks a voltage field gets on either side of the link: frame length, a finite value,
// the DBC range. Accepted leaves the physical value in `value`.
DecodeResult decode_voltage(const MessageRef& m, const SignalRef& s, const CanFrame& f,
                            double& value) noexcept {
  if (f.dlc != m.dlc) return DecodeResult::WrongDlc;
  const Decoded d = decode(s, f);
  if (d.status == CodecStatus::NotFinite) return DecodeResult::NotFinite;
  if (out_of_range(s, d.value)) return DecodeResult::OutOfRange;
  value = d.value;
  return DecodeResult::Accepted;
}

}  // namespace

ValveNodeLayout ValveNodeLayout::resolve(const DbcDatabase& db, const ValveNodeConfig& c) {
  ValveNodeLayout l;
  l.command_msg = node_message(db, c.command_message, c.node_id);
  l.command = resolve_signal(db, c.command_message, c.command_signal);
  l.enable = resolve_signal(db, c.command_message, c.enable_signal);
  l.alive = optional_signal(db, c.command_message, c.alive_counter_signal);
  l.status_msg = node_message(db, c.status_message, c.node_id);
  l.output = resolve_signal(db, c.status_message, c.output_signal);
  l.enabled = resolve_signal(db, c.status_message, c.enabled_signal);
  l.fault = resolve_signal(db, c.status_message, c.fault_signal);
  l.timeout = optional_signal(db, c.status_message, c.timeout_signal);
  l.fault_code = optional_signal(db, c.status_message, c.fault_code_signal);
  l.status_alive = optional_signal(db, c.status_message, c.status_alive_counter_signal);
  return l;
}

ValveNode::ValveNode(const DbcDatabase& db, const ValveNodeConfig& c)
    : l_(ValveNodeLayout::resolve(db, c)),
      stale_after_ns_(ms_to_ns(c.status_stale_after_ms)),
      heartbeat_(db, c.heartbeat, c.node_id) {
  if (c.status_stale_after_ms <= 0) throw std::invalid_argument("valve_node.status_stale_after_ms must be > 0");
  if (l_.alive.valid()) {
    if (l_.alive.field.length > 8) throw std::invalid_argument("valve_node.alive_counter_signal must be <= 8 bits");
    alive_mask_ = (uint64_t{1} << l_.alive.field.length) - 1;
  }
}

CodecStatus ValveNode::encode_command(double output, bool enable, CanFrame& out) noexcept {
  CanFrame f = l_.command_msg.make_frame();
  CodecStatus st = CodecStatus::Ok;
  if (!std::isfinite(output)) {
    st = CodecStatus::NotFinite;
    output = 0.0;
    enable = false;  // safe result: motor stopped
  }
  const CodecStatus vs = encode(l_.command, output, f);
  if (st == CodecStatus::Ok) st = vs;
  (void)encode_bits(l_.enable, enable ? 1 : 0, f);
  if (l_.alive.valid()) {
    (void)encode_bits(l_.alive, alive_, f);
    alive_ = static_cast<uint8_t>((alive_ + 1U) & alive_mask_);
  }
  out = f;
  return st;
}

DecodeResult ValveNode::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (l_.status_msg.matches(frame)) {
    double output = 0.0;
    r = decode_voltage(l_.status_msg, l_.output, frame, output);
    if (r == DecodeResult::Accepted) {
      ValveStatus s;
      s.output = output;
      s.enabled = flag(l_.enabled, frame);
      s.fault = flag(l_.fault, frame);
      s.stopped_by_timeout = flag(l_.timeout, frame);
      s.fault_code = byte_of(l_.fault_code, frame);
      s.alive_counter = byte_of(l_.status_alive, frame);
      s.timestamp_ns = frame.timestamp_ns;
      latest_ = s;
      fresh_.mark(frame.timestamp_ns);
    }
  } else if (heartbeat_.enabled() && heartbeat_.message().matches(frame)) {
    r = heartbeat_.on_frame(frame);
  }
  counters_.count(r);
  return r;
}

ValveNodeEmulator::ValveNodeEmulator(const DbcDatabase& db, const ValveNodeConfig& c)
    : l_(ValveNodeLayout::resolve(db, c)),
      timeout_ns_(ms_to_ns(c.command_timeout_ms)),
      heartbeat_(db, c.heartbeat, c.node_id) {
  if (c.command_timeout_ms <= 0) throw std::invalid_argument("valve_node.command_timeout_ms must be > 0");
}

DecodeResult ValveNodeEmulator::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (l_.command_msg.matches(frame)) {
    double output = 0.0;
    r = decode_voltage(l_.command_msg, l_.command, frame, output);
    if (r == DecodeResult::Accepted) {
      ValveCommand c;
      c.output = output;
      c.enable = flag(l_.enable, frame);
      c.alive_counter = byte_of(l_.alive, frame);
      c.timestamp_ns = frame.timestamp_ns;
      if (l_.alive.valid() && last_command_) {
        const uint64_t mask = (uint64_t{1} << l_.alive.field.length) - 1;
        if (c.alive_counter != ((last_command_->alive_counter + 1U) & mask)) ++alive_errors_;
      }
      last_command_ = c;
      fresh_.mark(frame.timestamp_ns);
    }
  }
  counters_.count(r);
  return r;
}

CodecStatus ValveNodeEmulator::encode_status(const ValveStatus& s, CanFrame& out) const noexcept {
  CanFrame f = l_.status_msg.make_frame();
  const CodecStatus st = encode(l_.output, s.output, f);
  if (st != CodecStatus::Ok && st != CodecStatus::Clamped) return st;
  (void)encode_bits(l_.enabled, s.enabled ? 1 : 0, f);
  (void)encode_bits(l_.fault, s.fault ? 1 : 0, f);
  if (l_.timeout.valid()) (void)encode_bits(l_.timeout, s.stopped_by_timeout ? 1 : 0, f);
  if (l_.fault_code.valid()) (void)encode_bits(l_.fault_code, s.fault_code, f);
  if (l_.status_alive.valid()) (void)encode_bits(l_.status_alive, s.alive_counter, f);
  out = f;
  return st;
}

}  // namespace spray::can
