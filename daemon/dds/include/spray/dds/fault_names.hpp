#pragma once
// Names of the supervisor's faults (fault_ids.hpp) as arrays/lists for Status and console lines.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "spray/daemon/fault_ids.hpp"

namespace spray::daemon {

constexpr std::array<std::string_view, kFaultCount> fault_names() {
  std::array<std::string_view, kFaultCount> names{};
  for (std::size_t i = 0; i < kFaultCount; ++i) names[i] = to_string(static_cast<FaultId>(i));
  return names;
}

// "over_pressure,speed_stale" (bits beyond kFaultCount as "fault_13"), or "none" for 0.
// Writes at most out.size()-1 chars plus a NUL; truncates with "..." when out is too small.
// Returns the length written. Allocation-free.
std::size_t format_fault_list(uint32_t active_faults, std::span<char> out) noexcept;

}  // namespace spray::daemon
