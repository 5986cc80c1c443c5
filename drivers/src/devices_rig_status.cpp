#include "spray/can/devices/rig_status.hpp"

#include <cmath>
#include <limits>

#include "spray/can/devices/j1939.hpp"

namespace spray::can {
namespace {

constexpr uint64_t all_ones(const SignalRef& s) noexcept {
  return s.field.length >= 64 ? ~uint64_t{0} : (uint64_t{1} << s.field.length) - 1;
}

// A NaN goes out as J1939 "not available" (all ones) rather than a plausible number.
CodecStatus put(const SignalRef& s, double v, CanFrame& f) noexcept {
  if (!std::isfinite(v)) {
    (void)encode_bits(s, all_ones(s), f);
    return CodecStatus::NotFinite;
  }
  return encode(s, v, f);
}

CodecStatus worst(CodecStatus a, CodecStatus b) noexcept { return a == CodecStatus::Ok ? b : a; }

double get(const SignalRef& s, const CanFrame& f) noexcept {
  const Decoded d = decode(s, f);
  if (j1939::classify(d.bits, s.field.length) == j1939::Range::NotAvailable) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return d.value;
}

}  // namespace

RigStatusCodec::RigStatusCodec(const DbcDatabase& db, const RigStatusConfig& c)
    : message_(resolve_message(db, c.message)),
      set_point_(resolve_signal(db, c.message, c.set_point_signal)),
      measured_(resolve_signal(db, c.message, c.measured_signal)),
      target_rate_(resolve_signal(db, c.message, c.target_rate_signal)),
      state_(resolve_signal(db, c.message, c.state_signal)),
      fault_(resolve_signal(db, c.message, c.fault_signal)) {}

CodecStatus RigStatusCodec::encode(const RigStatus& s, CanFrame& out) const noexcept {
  CanFrame f = message_.make_frame();
  CodecStatus st = put(set_point_, s.set_point_bar, f);
  st = worst(st, put(measured_, s.measured_bar, f));
  st = worst(st, put(target_rate_, s.target_rate_lpha, f));
  (void)encode_bits(state_, s.controller_state, f);
  (void)encode_bits(fault_, s.fault_bits, f);
  out = f;
  return st;
}

DecodeResult RigStatusCodec::decode(const CanFrame& frame, RigStatus& out) const noexcept {
  if (!message_.matches(frame)) return DecodeResult::NotMine;
  if (frame.dlc != message_.dlc) return DecodeResult::WrongDlc;
  out.set_point_bar = get(set_point_, frame);
  out.measured_bar = get(measured_, frame);
  out.target_rate_lpha = get(target_rate_, frame);
  out.controller_state = static_cast<uint8_t>(spray::can::decode(state_, frame).bits);
  out.fault_bits = static_cast<uint16_t>(spray::can::decode(fault_, frame).bits);
  return DecodeResult::Accepted;
}

}  // namespace spray::can
