#pragma once
// Encode/decode of DBC signals in CAN frames through precomputed handles.
// resolve_*() run at configuration time (they look names up and throw std::invalid_argument);
// everything taking a SignalRef is RT-safe: noexcept, no allocation, no string look-up.
#include <array>
#include <cstdint>
#include <string_view>

#include "spray/can/can_frame.hpp"
#include "spray/can/dbc.hpp"

namespace spray::can {

enum class CodecStatus : uint8_t {
  Ok,
  Clamped,      // encode: value limited to the signal's [min,max] or its raw range (still written)
  NotFinite,    // encode: NaN/Inf refused, frame untouched; decode: float field is NaN/Inf
  ShortFrame,   // the frame's DLC does not cover the signal (decode: no value; encode: untouched)
  MuxMismatch,  // decode: the frame carries another multiplexer value than this signal's
};

const char* to_string(CodecStatus status) noexcept;

// Where a field's bits sit, precomputed from the DBC start bit.
struct BitField {
  uint8_t shift = 0;      // LSB position in the little-endian (Intel) or big-endian (Motorola) 64-bit word
  uint8_t length = 0;     // 1..64; 0 = unresolved
  bool motorola = false;
  uint8_t bytes_needed = 0;  // smallest DLC that holds the field
};

// Makes the BitField of a DBC (start bit, length, byte order); throws std::invalid_argument if it
// does not fit in 8 bytes.
BitField make_bit_field(uint16_t dbc_start_bit, uint16_t length, ByteOrder order);

struct SignalRef {
  BitField field;
  ValueType value_type = ValueType::Integer;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;
  double maximum = 0.0;
  bool has_range = false;  // DBC [min|max] with min < max
  bool multiplexed = false;
  BitField mux_field;      // the message's multiplexor, if multiplexed
  uint64_t mux_value = 0;

  bool valid() const noexcept { return field.length != 0; }
};

struct MessageRef {
  uint32_t id = 0;
  bool extended = false;
  uint8_t dlc = 0;
  int cycle_time_ms = 0;  // 0 if the DBC gives none

  // Same identifier and frame format; error and remote (RTR, no data) frames never match.
  bool matches(const CanFrame& f) const noexcept {
    return !f.error && !f.remote && f.id == id && f.extended == extended;
  }
  // A frame with this id and DLC, data bytes set to fill (J1939 senders fill unused bytes with 0xFF).
  CanFrame make_frame(uint8_t fill = 0x00) const noexcept;
};

// Configuration time: name look-ups, throw std::invalid_argument naming what is missing.
SignalRef resolve_signal(const DbcMessage& message, std::string_view signal_name);
SignalRef resolve_signal(const DbcDatabase& db, std::string_view message_name, std::string_view signal_name);
MessageRef resolve_message(const DbcMessage& message);  // throws if DLC > 8 (classic CAN only)
MessageRef resolve_message(const DbcDatabase& db, std::string_view message_name);

// Raw bit access (unsigned, no sign extension).
uint64_t extract_bits(const BitField& field, const std::array<uint8_t, 8>& data) noexcept;
void insert_bits(const BitField& field, uint64_t bits, std::array<uint8_t, 8>& data) noexcept;

struct Decoded {
  CodecStatus status = CodecStatus::Ok;
  double value = 0.0;  // physical = raw * factor + offset (valid if status is Ok or NotFinite)
  uint64_t bits = 0;   // the raw field as on the bus (for J1939 error / not-available checks)
};

// Raw bits -> physical value (sign extension, float32/64, factor and offset).
double bits_to_physical(const SignalRef& signal, uint64_t bits) noexcept;
// Raw bits -> raw integer (sign-extended for signed signals), before factor and offset.
int64_t bits_to_integer(const SignalRef& signal, uint64_t bits) noexcept;
Decoded decode(const SignalRef& signal, const CanFrame& frame) noexcept;

// Physical -> rounded (half away from zero), clamped raw value written into frame.data;
// writes the multiplexor value too for a multiplexed signal.
CodecStatus encode(const SignalRef& signal, double physical, CanFrame& frame) noexcept;
// Writes raw bits as they are (masked to the field's length), plus the multiplexor value.
CodecStatus encode_bits(const SignalRef& signal, uint64_t bits, CanFrame& frame) noexcept;

}  // namespace spray::can
