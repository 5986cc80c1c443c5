#include "spray/dds/telemetry_csv.hpp"

#include <fmt/format.h>

#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {

std::size_t format_telemetry_csv_row(const TelemetrySample& s, std::span<char> out) noexcept {
  if (out.empty()) return 0;
  try {
    const auto r = fmt::format_to_n(
        out.data(), out.size(),
        "{:.6f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
        "{},{},{},{},{}\n",
        static_cast<double>(s.t_ns) * 1e-9, s.p_raw_bar, s.p_filt_bar, s.p_set_bar, s.p_true_bar,
        s.speed_mps, s.speed_filt_mps, s.target_rate_lpha, s.applied_rate_lpha, s.valve_cmd_v,
        s.observer_x_deg, s.observer_xd_deg, s.measured_x_deg, s.sections_cmd_mask,
        s.sections_fb_mask, s.active_faults, static_cast<unsigned>(s.state), view(s.controller));
    return r.size <= out.size() ? r.size : 0;
  } catch (...) {
    return 0;
  }
}

}  // namespace spray::daemon
