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

ValveNode::ValveNode(const DbcDatabase& db, const ValveNodeConfig& c)
    : command_msg_(node_message(db, c.command_message, c.node_id)),
      command_(resolve_signal(db, c.command_message, c.command_signal)),
      enable_(resolve_signal(db, c.command_message, c.enable_signal)),
      alive_sig_(optional_signal(db, c.command_message, c.alive_counter_signal)),
      status_msg_(node_message(db, c.status_message, c.node_id)),
      output_(resolve_signal(db, c.status_message, c.output_signal)),
      enabled_(resolve_signal(db, c.status_message, c.enabled_signal)),
      fault_(resolve_signal(db, c.status_message, c.fault_signal)),
      timeout_(optional_signal(db, c.status_message, c.timeout_signal)),
      fault_code_(optional_signal(db, c.status_message, c.fault_code_signal)),
      status_alive_(optional_signal(db, c.status_message, c.status_alive_counter_signal)),
      stale_after_ns_(ms_to_ns(c.status_stale_after_ms)),
      heartbeat_(db, c.heartbeat, c.node_id) {
  if (c.status_stale_after_ms <= 0) throw std::invalid_argument("valve_node.status_stale_after_ms must be > 0");
  if (alive_sig_.valid()) {
    if (alive_sig_.field.length > 8) throw std::invalid_argument("valve_node.alive_counter_signal must be <= 8 bits");
    alive_mask_ = (uint64_t{1} << alive_sig_.field.length) - 1;
  }
}

CodecStatus ValveNode::encode_command(double output, bool enable, CanFrame& out) noexcept {
  CanFrame f = command_msg_.make_frame();
  CodecStatus st = CodecStatus::Ok;
  if (!std::isfinite(output)) {
    st = CodecStatus::NotFinite;
    output = 0.0;
    enable = false;  // safe result: motor stopped
  }
  const CodecStatus vs = encode(command_, output, f);
  if (st == CodecStatus::Ok) st = vs;
  (void)encode_bits(enable_, enable ? 1 : 0, f);
  if (alive_sig_.valid()) {
    (void)encode_bits(alive_sig_, alive_, f);
    alive_ = static_cast<uint8_t>((alive_ + 1U) & alive_mask_);
  }
  out = f;
  return st;
}

DecodeResult ValveNode::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (status_msg_.matches(frame)) {
    double output = 0.0;
    r = decode_voltage(status_msg_, output_, frame, output);
    if (r == DecodeResult::Accepted) {
      ValveStatus s;
      s.output = output;
      s.enabled = flag(enabled_, frame);
      s.fault = flag(fault_, frame);
      s.stopped_by_timeout = flag(timeout_, frame);
      s.fault_code = byte_of(fault_code_, frame);
      s.alive_counter = byte_of(status_alive_, frame);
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
    : command_msg_(node_message(db, c.command_message, c.node_id)),
      command_(resolve_signal(db, c.command_message, c.command_signal)),
      enable_(resolve_signal(db, c.command_message, c.enable_signal)),
      alive_sig_(optional_signal(db, c.command_message, c.alive_counter_signal)),
      status_msg_(node_message(db, c.status_message, c.node_id)),
      output_(resolve_signal(db, c.status_message, c.output_signal)),
      enabled_(resolve_signal(db, c.status_message, c.enabled_signal)),
      fault_(resolve_signal(db, c.status_message, c.fault_signal)),
      timeout_(optional_signal(db, c.status_message, c.timeout_signal)),
      fault_code_(optional_signal(db, c.status_message, c.fault_code_signal)),
      status_alive_(optional_signal(db, c.status_message, c.status_alive_counter_signal)),
      timeout_ns_(ms_to_ns(c.command_timeout_ms)),
      heartbeat_(db, c.heartbeat, c.node_id) {
  if (c.command_timeout_ms <= 0) throw std::invalid_argument("valve_node.command_timeout_ms must be > 0");
}

DecodeResult ValveNodeEmulator::on_frame(const CanFrame& frame) noexcept {
  DecodeResult r = DecodeResult::NotMine;
  if (command_msg_.matches(frame)) {
    double output = 0.0;
    r = decode_voltage(command_msg_, command_, frame, output);
    if (r == DecodeResult::Accepted) {
      ValveCommand c;
      c.output = output;
      c.enable = flag(enable_, frame);
      c.alive_counter = byte_of(alive_sig_, frame);
      c.timestamp_ns = frame.timestamp_ns;
      if (alive_sig_.valid() && last_command_) {
        const uint64_t mask = (uint64_t{1} << alive_sig_.field.length) - 1;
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
  CanFrame f = status_msg_.make_frame();
  const CodecStatus st = encode(output_, s.output, f);
  if (st != CodecStatus::Ok && st != CodecStatus::Clamped) return st;
  (void)encode_bits(enabled_, s.enabled ? 1 : 0, f);
  (void)encode_bits(fault_, s.fault ? 1 : 0, f);
  if (timeout_.valid()) (void)encode_bits(timeout_, s.stopped_by_timeout ? 1 : 0, f);
  if (fault_code_.valid()) (void)encode_bits(fault_code_, s.fault_code, f);
  if (status_alive_.valid()) (void)encode_bits(status_alive_, s.alive_counter, f);
  out = f;
  return st;
}

}  // namespace spray::can
