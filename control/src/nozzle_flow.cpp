#include "spray/control/nozzle_flow.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spray::control {
namespace {
// ISO 10625 colour-coded sizes: q_ref at 3 bar (rigs.md).
constexpr std::array<std::pair<std::string_view, double>, 9> kIsoSizes{{
    {"01", 0.4}, {"015", 0.6}, {"02", 0.8}, {"025", 1.0}, {"03", 1.2},
    {"04", 1.6}, {"05", 2.0}, {"06", 2.4}, {"08", 3.2}}};
}  // namespace

double iso10625_reference_flow_lpm(std::string_view size_code) {
  for (const auto& [code, q] : kIsoSizes) {
    if (code == size_code) return q;
  }
  throw std::invalid_argument("nozzle_size: unknown ISO 10625 size code '" + std::string(size_code) +
                              "' (expected one of 01 015 02 025 03 04 05 06 08)");
}

double NozzleModel::flow_lpm(double p_bar) const noexcept {
  if (!std::isfinite(p_bar) || p_bar <= 0.0) return 0.0;
  return q_ref_lpm * std::sqrt(p_bar / p_ref_bar);
}

double NozzleModel::pressure_bar(double q_lpm) const noexcept {
  if (!std::isfinite(q_lpm) || q_lpm <= 0.0) return 0.0;
  const double r = q_lpm / q_ref_lpm;
  return p_ref_bar * r * r;
}

void validate(const NozzleModel& m) {
  if (!std::isfinite(m.q_ref_lpm) || m.q_ref_lpm <= 0.0)
    throw std::invalid_argument("nozzle q_ref_lpm must be finite and > 0");
  if (!std::isfinite(m.p_ref_bar) || m.p_ref_bar <= 0.0)
    throw std::invalid_argument("nozzle p_ref_bar must be finite and > 0");
}

NozzleModel make_nozzle_model(std::string_view iso_size_code) {
  return NozzleModel{iso10625_reference_flow_lpm(iso_size_code), kIsoReferencePressure_bar};
}

double rate_lpha_from_flow(double q_lpm, double speed_mps, double width_m, int nozzles) noexcept {
  if (!(speed_mps > 0.0) || !(width_m > 0.0) || !std::isfinite(q_lpm)) return 0.0;
  return q_lpm * nozzles * 1e4 / (speed_mps * width_m * 60.0);  // 000 eq. (1)
}

double flow_lpm_for_rate(double rate_lpha, double speed_mps, double width_m, int nozzles) noexcept {
  if (!std::isfinite(rate_lpha) || !std::isfinite(speed_mps) || !std::isfinite(width_m) || nozzles <= 0)
    return 0.0;
  return rate_lpha * speed_mps * width_m * 60.0 / (1e4 * nozzles);  // 000 eq. (1) solved for q
}

double boom_flow_lpm_001(double rate_lpha, double speed_kmh, int nozzles, double spacing_cm) noexcept {
  return rate_lpha * speed_kmh * nozzles * spacing_cm / 60000.0;  // 001 eq. (1)
}

}  // namespace spray::control
