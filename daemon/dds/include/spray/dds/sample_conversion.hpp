#pragma once
// Conversions between the loop's plain structs (telemetry_types.hpp) and the IDL samples
// (spray_rig.idl). Pure, allocation-free: both sides are fixed-size.
#include <string_view>

#include "spray/daemon/telemetry_types.hpp"
#include "spray_rig.h"

namespace spray::daemon {

// Identity fields of a Status that the loop does not know.
struct StatusIdentity {
  std::string_view rig_id, config_identity, version;
};

// Copies s into a fixed char array, always NUL-terminated, truncating.
template <std::size_t N>
void copy_bounded(char (&dst)[N], std::string_view s) noexcept {
  const std::size_t n = s.size() < N - 1 ? s.size() : N - 1;
  for (std::size_t i = 0; i < n; ++i) dst[i] = s[i];
  for (std::size_t i = n; i < N; ++i) dst[i] = '\0';
}

// The string in a NUL-terminated (or full) fixed char array.
std::string_view bounded_view(const char* s, std::size_t capacity) noexcept;
inline std::string_view view(const ShortName& s) noexcept { return bounded_view(s.data(), s.size()); }

void to_dds(const TelemetrySample& in, std::string_view rig_id, spray_rig_Telemetry& out) noexcept;
void from_dds(const spray_rig_Telemetry& in, TelemetrySample& out) noexcept;

void to_dds(const StatusSnapshot& in, const StatusIdentity& id, spray_rig_Status& out) noexcept;

void to_dds(const OperatorCommand& in, std::string_view rig_id, spray_rig_Command& out) noexcept;
// Unknown IDL kinds keep their number, so CommandValidator can reject them by value.
void from_dds(const spray_rig_Command& in, OperatorCommand& out) noexcept;

}  // namespace spray::daemon
