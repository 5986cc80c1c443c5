#include "spray/dashboard/task_document.hpp"

#include <cmath>
#include <cstring>
#include <string>

namespace spray::dashboard {
namespace {

std::string text(const char* s, std::size_t n) { return std::string(s, strnlen(s, n)); }
// NaN/inf are not JSON: null.
nlohmann::ordered_json num(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); }

const char* state_name(uint8_t s) {
  switch (s) {
    case 0: return "ok";
    case 1: return "warning";
    case 2: return "holding";
    default: return "closed";
  }
}
const char* quality_name(uint8_t q) {
  switch (q) {
    case 1: return "gps";
    case 2: return "dgps";
    case 3: return "rtk_float";
    case 4: return "rtk_fixed";
    default: return "none";
  }
}

}  // namespace

nlohmann::ordered_json task_state_json(const spray_rig_TaskState& s, double age_s) {
  nlohmann::ordered_json j;
  j["rig_id"] = text(s.rig_id, sizeof s.rig_id);
  j["job_id"] = text(s.job_id, sizeof s.job_id);
  j["age_s"] = age_s;
  j["mode"] = s.mode == 0 ? "auto" : "manual";
  j["gnss"] = {{"state", state_name(s.gnss_state)},
               {"fault", s.gnss_state >= 2},
               {"reason", text(s.gnss_reason, sizeof s.gnss_reason)},
               {"quality", quality_name(s.fix_quality)},
               {"eph_m", num(s.eph_m)},
               {"hold_left_m", num(s.hold_left_m)},
               {"faults", s.gnss_faults}};
  j["vehicle"] = {{"lat", num(s.lat_deg)}, {"lon", num(s.lon_deg)}, {"track_deg", num(s.track_deg)},
                  {"speed_mps", num(s.speed_mps)}};
  const unsigned n = std::min<unsigned>(s.sections, 64);
  nlohmann::ordered_json sections = nlohmann::ordered_json::array();
  for (unsigned i = 0; i < n; ++i)
    sections.push_back({{"cmd", ((s.sections_cmd_mask >> i) & 1u) != 0}, {"open", ((s.sections_fb_mask >> i) & 1u) != 0}});
  j["sections"] = sections;
  nlohmann::ordered_json edges = nlohmann::ordered_json::array();
  const unsigned e = std::min<unsigned>(s.boom_edge_count, spray_rig_MAX_BOOM_EDGES);
  for (unsigned k = 0; k < e; ++k) edges.push_back({num(s.boom_edge_lat[k]), num(s.boom_edge_lon[k])});
  j["boom_edges"] = edges;  // [lat, lon], left to right
  j["target_rate_lpha"] = num(s.target_rate_lpha);
  const double left = std::max(0.0, s.area_total_ha - s.area_done_ha);
  j["totals"] = {{"area_total_ha", num(s.area_total_ha)}, {"area_done_ha", num(s.area_done_ha)},
                 {"area_left_ha", num(left)}, {"volume_l", num(s.volume_l)}};
  j["commands_sent"] = s.commands_sent;
  return j;
}

}  // namespace spray::dashboard
