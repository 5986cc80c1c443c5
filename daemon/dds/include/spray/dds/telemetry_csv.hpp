#pragma once
// The telemetry CSV layout shared by spray-rigd --telemetry-csv and spray-telemetry --csv.
#include <cstddef>
#include <span>
#include <string_view>

#include "spray/daemon/telemetry_types.hpp"

namespace spray::daemon {

inline constexpr std::string_view kTelemetryCsvHeader =
    "t_s,p_raw_bar,p_filt_bar,p_set_bar,p_true_bar,speed_mps,speed_filt_mps,target_rate_lpha,"
    "applied_rate_lpha,valve_cmd_v,observer_x_deg,observer_xd_deg,measured_x_deg,sections_cmd,"
    "sections_fb,faults,state,controller";

inline constexpr std::size_t kTelemetryCsvRowMax = 512;

// One row with a trailing '\n': t_s with 6 decimals (µs), pressures/speeds/angles with 4-6
// significant digits, masks and state as decimal integers, controller as its name. Returns the
// length, or 0 when `out` is too small. Allocation-free.
std::size_t format_telemetry_csv_row(const TelemetrySample& s, std::span<char> out) noexcept;

}  // namespace spray::daemon
