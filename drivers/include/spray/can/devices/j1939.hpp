#pragma once
// J1939 / ISO 11783 identifier fields and parameter-range conventions (J1939-71). RT-safe.
#include <cstdint>

namespace spray::can::j1939 {

constexpr uint8_t priority(uint32_t id) noexcept { return static_cast<uint8_t>((id >> 26) & 0x7U); }
constexpr uint8_t source_address(uint32_t id) noexcept { return static_cast<uint8_t>(id & 0xFFU); }
// PDU1 (PF < 240): the PS byte is a destination address, not part of the PGN.
constexpr uint32_t pgn(uint32_t id) noexcept {
  const uint32_t pf = (id >> 16) & 0xFFU;
  return pf < 240U ? (id >> 8) & 0x3FF00U : (id >> 8) & 0x3FFFFU;
}
constexpr uint32_t with_source_address(uint32_t id, uint8_t sa) noexcept { return (id & ~0xFFU) | sa; }

enum class Range : uint8_t { Valid, Reserved, Error, NotAvailable };

// Classifies a raw parameter: for n >= 8 bits by its top byte (0xFF n/a, 0xFE error,
// 0xFB..0xFD reserved, e.g. 0xFF00-0xFFFF / 0xFE00-0xFEFF for 2 bytes); for 2..7-bit states,
// all ones is n/a and all ones minus one is error (2 bits: 0b11 n/a, 0b10 error).
constexpr Range classify(uint64_t bits, uint8_t length) noexcept {
  if (length >= 8 && length <= 64) {
    const auto top = static_cast<uint8_t>(bits >> (length - 8));
    if (top == 0xFF) return Range::NotAvailable;
    if (top == 0xFE) return Range::Error;
    if (top >= 0xFB) return Range::Reserved;
    return Range::Valid;
  }
  if (length >= 2 && length < 8) {
    const uint64_t all = (uint64_t{1} << length) - 1;
    if (bits == all) return Range::NotAvailable;
    if (bits == all - 1) return Range::Error;
  }
  return Range::Valid;
}

}  // namespace spray::can::j1939
