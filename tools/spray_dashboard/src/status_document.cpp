#include "spray/dashboard/status_document.hpp"

#include "spray/telemetry_tool/status_json.hpp"

#include <cmath>

namespace spray::dashboard {
namespace {

// The set point window fields arrive with a later IDL (setpoint_status, hold_speed_*_mps): shown
// when the generated struct has them, absent otherwise, so this builds against either IDL.
template <typename S>
void add_setpoint(nlohmann::ordered_json& j, const S& s) {
  nlohmann::ordered_json sp = nlohmann::ordered_json::object();
  if constexpr (requires { s.setpoint_status; }) sp["status"] = s.setpoint_status;
  if constexpr (requires { s.hold_speed_min_mps; }) sp["hold_speed_min_mps"] = s.hold_speed_min_mps;
  if constexpr (requires { s.hold_speed_max_mps; }) sp["hold_speed_max_mps"] = s.hold_speed_max_mps;
  if (!sp.empty()) j["setpoint"] = std::move(sp);
}

// Section valves' learnt timing (docs/section-valves.md): shown when the IDL carries it.
template <typename S>
void add_section_valves(nlohmann::ordered_json& j, const S& s) {
  if constexpr (requires { s.section_lead_open_s; }) {
    nlohmann::ordered_json v;
    auto secs = nlohmann::ordered_json::array();
    for (int i = 0; i < static_cast<int>(s.section_count) && i < 64; ++i) {
      const auto k = static_cast<std::size_t>(i);
      secs.push_back({{"section", i + 1},
                      {"open_s", s.section_open_s[k]}, {"open_unc_s", s.section_open_unc_s[k]},
                      {"close_s", s.section_close_s[k]}, {"close_unc_s", s.section_close_unc_s[k]},
                      {"open_first_s", s.section_open_first_s[k]},
                      {"close_first_s", s.section_close_first_s[k]},
                      {"slowed", ((s.section_slowed_mask >> i) & 1U) != 0U},
                      {"deadline_short", ((s.section_deadline_short_mask >> i) & 1U) != 0U}});
    }
    // Learnt dead time per section and direction, the return valve's learnt delay (NaN: null).
    if constexpr (requires { s.return_delay_lower_identified_s; }) {
      const auto num = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); };
      for (std::size_t k = 0; k < secs.size(); ++k) {
        secs[k]["open_dead_s"] = num(s.section_open_dead_s[k]);
        secs[k]["open_dead_lo_s"] = num(s.section_open_dead_lo_s[k]);
        secs[k]["open_dead_hi_s"] = num(s.section_open_dead_hi_s[k]);
        secs[k]["open_dead_onsets"] = s.section_open_dead_onsets[k];
        secs[k]["close_dead_s"] = num(s.section_close_dead_s[k]);
        secs[k]["close_dead_lo_s"] = num(s.section_close_dead_lo_s[k]);
        secs[k]["close_dead_hi_s"] = num(s.section_close_dead_hi_s[k]);
        secs[k]["close_dead_onsets"] = s.section_close_dead_onsets[k];
      }
      v["dead_told"] = s.section_dead_told;
      v["return_delay"] = {
          {"lower", {{"learnt_s", num(s.return_delay_lower_s)}, {"samples", s.return_delay_lower_samples},
                     {"identified_s", num(s.return_delay_lower_identified_s)}}},
          {"raise", {{"learnt_s", num(s.return_delay_raise_s)}, {"samples", s.return_delay_raise_samples},
                     {"identified_s", num(s.return_delay_raise_identified_s)}}}};
    }
    v["sections"] = std::move(secs);
    v["lead_open_s"] = s.section_lead_open_s;
    v["lead_close_s"] = s.section_lead_close_s;
    j["section_valves"] = std::move(v);
  }
}
// Speed fusion (wheel + ground source): the slip estimate and the sources' states, when the IDL
// has them.
template <typename S>
void add_speed_fusion(nlohmann::ordered_json& j, const S& s) {
  if constexpr (requires { s.speed_fusion_active; }) {
    static constexpr const char* kSources[] = {"none", "radar", "gnss", "machine-selected"};
    nlohmann::ordered_json f;
    f["active"] = s.speed_fusion_active;
    f["slip"] = s.speed_slip;
    f["slip_sigma"] = s.speed_slip_sigma;
    f["fused_mps"] = s.speed_fused_mps;
    f["fused_sigma_mps"] = s.speed_fused_sigma_mps;
    f["ground_source"] = s.speed_ground_source < 4 ? kSources[s.speed_ground_source] : "?";
    f["ground_age_s"] = s.speed_ground_age_s;
    f["ground_dropout"] = s.speed_ground_dropout;
    f["sources_disagree"] = s.speed_sources_disagree;
    j["speed_fusion"] = std::move(f);
  }
}

}  // namespace

nlohmann::ordered_json dashboard_part(const FaultHistory& history, const DashboardInfo& info) {
  nlohmann::ordered_json d;
  if (info.telemetry_age_s >= 0)
    d["telemetry_age_s"] = info.telemetry_age_s;
  else
    d["telemetry_age_s"] = nullptr;
  d["stale"] = info.telemetry_age_s < 0 || info.telemetry_age_s > info.stale_after_s;
  d["commands_enabled"] = info.commands_enabled;
  d["sections"] = info.sections;
  d["stream_hz"] = info.stream_hz;
  auto events = nlohmann::ordered_json::array();
  for (const auto& e : history.events())
    events.push_back({{"t_s", e.t_s}, {"wall_s", e.wall_s}, {"name", e.name}, {"raised", e.raised}});
  d["fault_history"] = std::move(events);
  return d;
}

nlohmann::ordered_json status_document(const spray_rig_Status& s, const FaultHistory& history,
                                       const DashboardInfo& info) {
  nlohmann::ordered_json j = daemon::status_to_json(s);
  add_setpoint(j, s);
  add_section_valves(j, s);
  add_speed_fusion(j, s);
  j["dashboard"] = dashboard_part(history, info);
  return j;
}

}  // namespace spray::dashboard
