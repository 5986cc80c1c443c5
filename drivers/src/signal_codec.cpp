// DBC signal bit layout and scaling. Byte-order conventions (as cantools and canmatrix use them):
// Intel (@1): start bit = LSB, bit n is bit n%8 of byte n/8, the field grows to higher bits.
// Motorola (@0): start bit = MSB in the same "sawtooth" numbering; the field continues to lower
// bits of the byte and then into the next byte from bit 7. In MSB0 numbering (bit 0 = MSB of
// byte 0) the MSB sits at 8*(s/8) + 7 - s%8 and the field is contiguous from there.
#include "spray/can/signal_codec.hpp"

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spray::can {
namespace {

constexpr uint64_t mask_of(uint8_t length) noexcept {
  return length >= 64 ? ~uint64_t{0} : ((uint64_t{1} << length) - 1);
}

// The payload as one 64-bit word, byte 0 first (Motorola) or last (Intel): one load and at most
// one byte swap instead of a loop of eight shifts (every frame of every cycle comes through here).
uint64_t word_of(const std::array<uint8_t, 8>& d, bool motorola) noexcept {
  uint64_t w = 0;
  std::memcpy(&w, d.data(), sizeof w);
  const bool swap = motorola == (std::endian::native == std::endian::little);
  return swap ? __builtin_bswap64(w) : w;
}

void store_word(uint64_t w, std::array<uint8_t, 8>& d, bool motorola) noexcept {
  const bool swap = motorola == (std::endian::native == std::endian::little);
  if (swap) w = __builtin_bswap64(w);
  std::memcpy(d.data(), &w, sizeof w);
}

bool mux_matches(const SignalRef& s, const CanFrame& f) noexcept {
  return !s.multiplexed || extract_bits(s.mux_field, f.data) == s.mux_value;
}

}  // namespace

const char* to_string(CodecStatus status) noexcept {
  switch (status) {
    case CodecStatus::Ok: return "ok";
    case CodecStatus::Clamped: return "clamped";
    case CodecStatus::NotFinite: return "not finite";
    case CodecStatus::ShortFrame: return "short frame";
    case CodecStatus::MuxMismatch: return "multiplexer mismatch";
  }
  return "?";
}

BitField make_bit_field(uint16_t dbc_start_bit, uint16_t length, ByteOrder order) {
  if (length < 1 || length > 64) {
    throw std::invalid_argument("signal length " + std::to_string(length) + " is not within 1..64");
  }
  BitField f;
  f.length = static_cast<uint8_t>(length);
  f.motorola = order == ByteOrder::Motorola;
  const unsigned first = f.motorola ? 8U * (dbc_start_bit / 8U) + 7U - dbc_start_bit % 8U : dbc_start_bit;
  const unsigned end = first + length;  // one past the last bit in Intel / MSB0 numbering
  if (dbc_start_bit >= 64 || end > 64) {
    throw std::invalid_argument("signal at start bit " + std::to_string(dbc_start_bit) + " with length " +
                                std::to_string(length) + " does not fit in 8 bytes");
  }
  f.shift = static_cast<uint8_t>(f.motorola ? 64 - end : first);
  f.bytes_needed = static_cast<uint8_t>((end + 7) / 8);
  return f;
}

CanFrame MessageRef::make_frame(uint8_t fill) const noexcept {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.dlc = dlc;
  f.data.fill(0);
  for (unsigned i = 0; i < dlc && i < 8; ++i) f.data[i] = fill;
  return f;
}

SignalRef resolve_signal(const DbcMessage& message, std::string_view signal_name) {
  const DbcSignal* s = message.find_signal(signal_name);
  if (s == nullptr) {
    throw std::invalid_argument("DBC message '" + message.name + "' has no signal '" + std::string(signal_name) + "'");
  }
  SignalRef r;
  try {
    r.field = make_bit_field(s->start_bit, s->length, s->byte_order);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("signal '" + s->name + "' of '" + message.name + "': " + e.what());
  }
  if (r.field.bytes_needed > message.dlc) {
    throw std::invalid_argument("signal '" + s->name + "' does not fit in the DLC of '" + message.name + "'");
  }
  r.value_type = s->value_type;
  r.is_signed = s->is_signed;
  r.factor = s->factor;
  r.offset = s->offset;
  r.minimum = s->minimum;
  r.maximum = s->maximum;
  r.has_range = s->has_range();
  if (s->mux_role == MuxRole::Multiplexed) {
    const DbcSignal* m = message.multiplexor();
    if (m == nullptr) throw std::invalid_argument("message '" + message.name + "' has no multiplexor");
    r.multiplexed = true;
    r.mux_field = make_bit_field(m->start_bit, m->length, m->byte_order);
    r.mux_value = s->mux_value;
  }
  return r;
}

SignalRef resolve_signal(const DbcDatabase& db, std::string_view message_name, std::string_view signal_name) {
  const DbcMessage* m = db.find_message(message_name);
  if (m == nullptr) {
    throw std::invalid_argument("DBC '" + db.filename + "' has no message '" + std::string(message_name) + "'");
  }
  return resolve_signal(*m, signal_name);
}

MessageRef resolve_message(const DbcMessage& message) {
  if (message.dlc > 8) {
    throw std::invalid_argument("message '" + message.name + "' has DLC " + std::to_string(message.dlc) +
                                ": only classic CAN (<= 8 bytes) is supported");
  }
  MessageRef r;
  r.id = message.id;
  r.extended = message.extended;
  r.dlc = message.dlc;
  r.cycle_time_ms = message.cycle_time_ms.value_or(0);
  return r;
}

MessageRef resolve_message(const DbcDatabase& db, std::string_view message_name) {
  const DbcMessage* m = db.find_message(message_name);
  if (m == nullptr) {
    throw std::invalid_argument("DBC '" + db.filename + "' has no message '" + std::string(message_name) + "'");
  }
  return resolve_message(*m);
}

uint64_t extract_bits(const BitField& field, const std::array<uint8_t, 8>& data) noexcept {
  return (word_of(data, field.motorola) >> field.shift) & mask_of(field.length);
}

void insert_bits(const BitField& field, uint64_t bits, std::array<uint8_t, 8>& data) noexcept {
  const uint64_t mask = mask_of(field.length) << field.shift;
  uint64_t w = word_of(data, field.motorola);
  w = (w & ~mask) | ((bits << field.shift) & mask);
  store_word(w, data, field.motorola);
}

int64_t bits_to_integer(const SignalRef& s, uint64_t bits) noexcept {
  if (s.is_signed && s.field.length < 64 && ((bits >> (s.field.length - 1)) & 1U) != 0) {
    return static_cast<int64_t>(bits | ~mask_of(s.field.length));  // sign extension
  }
  return static_cast<int64_t>(bits);
}

double bits_to_physical(const SignalRef& s, uint64_t bits) noexcept {
  double raw = 0.0;
  switch (s.value_type) {
    case ValueType::Float32: raw = static_cast<double>(std::bit_cast<float>(static_cast<uint32_t>(bits))); break;
    case ValueType::Float64: raw = std::bit_cast<double>(bits); break;
    case ValueType::Integer:
      raw = s.is_signed ? static_cast<double>(bits_to_integer(s, bits)) : static_cast<double>(bits);
      break;
  }
  return raw * s.factor + s.offset;
}

Decoded decode(const SignalRef& s, const CanFrame& frame) noexcept {
  Decoded d;
  if (!s.valid() || frame.dlc < s.field.bytes_needed ||
      (s.multiplexed && frame.dlc < s.mux_field.bytes_needed)) {
    d.status = CodecStatus::ShortFrame;
    return d;
  }
  if (!mux_matches(s, frame)) {
    d.status = CodecStatus::MuxMismatch;
    return d;
  }
  d.bits = extract_bits(s.field, frame.data);
  d.value = bits_to_physical(s, d.bits);
  if (!std::isfinite(d.value)) d.status = CodecStatus::NotFinite;
  return d;
}

CodecStatus encode_bits(const SignalRef& s, uint64_t bits, CanFrame& frame) noexcept {
  if (!s.valid() || frame.dlc < s.field.bytes_needed || (s.multiplexed && frame.dlc < s.mux_field.bytes_needed)) {
    return CodecStatus::ShortFrame;
  }
  insert_bits(s.field, bits, frame.data);
  if (s.multiplexed) insert_bits(s.mux_field, s.mux_value, frame.data);
  return CodecStatus::Ok;
}

CodecStatus encode(const SignalRef& s, double physical, CanFrame& frame) noexcept {
  if (!std::isfinite(physical)) return CodecStatus::NotFinite;
  bool clamped = false;
  if (s.has_range && (physical < s.minimum || physical > s.maximum)) {
    physical = physical < s.minimum ? s.minimum : s.maximum;
    clamped = true;
  }
  const double x = (physical - s.offset) / s.factor;
  uint64_t bits = 0;
  switch (s.value_type) {
    case ValueType::Float32: {
      double v = x;
      if (std::fabs(v) > static_cast<double>(FLT_MAX)) {
        v = std::copysign(static_cast<double>(FLT_MAX), v);
        clamped = true;
      }
      bits = std::bit_cast<uint32_t>(static_cast<float>(v));
      break;
    }
    case ValueType::Float64:
      if (!std::isfinite(x)) return CodecStatus::NotFinite;
      bits = std::bit_cast<uint64_t>(x);
      break;
    case ValueType::Integer: {
      const int len = s.field.length;
      const double r = std::round(x);
      // Raw range: [0, 2^len) unsigned, [-2^(len-1), 2^(len-1)) signed.
      const double lo = s.is_signed ? -std::ldexp(1.0, len - 1) : 0.0;
      const double hi_excl = std::ldexp(1.0, s.is_signed ? len - 1 : len);
      if (!(r >= lo)) {  // also catches NaN from a huge factor ratio
        bits = s.is_signed ? (uint64_t{1} << (len - 1)) : 0;
        clamped = true;
      } else if (r >= hi_excl) {
        bits = s.is_signed ? mask_of(static_cast<uint8_t>(len - 1)) : mask_of(static_cast<uint8_t>(len));
        clamped = true;
      } else if (s.is_signed) {
        bits = static_cast<uint64_t>(static_cast<int64_t>(r));
      } else {
        bits = static_cast<uint64_t>(r);
      }
      break;
    }
  }
  const CodecStatus st = encode_bits(s, bits, frame);
  if (st != CodecStatus::Ok) return st;
  return clamped ? CodecStatus::Clamped : CodecStatus::Ok;
}

}  // namespace spray::can
