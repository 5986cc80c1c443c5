#pragma once
// Receive filters by identifier: id + mask, standard or extended, with SocketCAN's semantics
// (match when (frame.id & mask) == (id & mask) and the frame format agrees). Used as kernel
// filters by SocketCanBus and in software by VirtualCanBus. Pure, no heap.
#include <cstdint>
#include <span>

#include "spray/can/can_frame.hpp"

namespace spray::can {

inline constexpr uint32_t kStdIdMask = 0x7FFU;
inline constexpr uint32_t kExtIdMask = 0x1FFFFFFFU;

struct CanFilter {
  uint32_t id = 0;
  uint32_t mask = kStdIdMask;
  bool extended = false;

  static constexpr CanFilter exact_std(uint32_t std_id) { return {std_id, kStdIdMask, false}; }
  static constexpr CanFilter exact_ext(uint32_t ext_id) { return {ext_id, kExtIdMask, true}; }
  // J1939: any source address of one PGN (id = priority/PGN bits, SA byte ignored).
  static constexpr CanFilter ext_ignoring_source(uint32_t ext_id) {
    return {ext_id & 0x1FFFFF00U, 0x03FFFF00U, true};
  }

  // Data and remote frames only: error frames are selected by the error mask, not by filters.
  constexpr bool matches(const CanFrame& f) const {
    return !f.error && f.extended == extended && (f.id & mask) == (id & mask);
  }
};

// Throws std::invalid_argument naming `what` (e.g. "can.filters[2]") when id or mask has bits
// outside the 11/29-bit range.
void validate_filter(const CanFilter& filter, const char* what);

// True when no filters are given (receive everything) or any filter matches.
bool passes_filters(std::span<const CanFilter> filters, const CanFrame& frame);

}  // namespace spray::can
