#include "spray/telemetry_tool/status_json.hpp"

#include <cmath>

#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

template <std::size_t N>
std::string str(const char (&s)[N]) {
  return std::string(bounded_view(s, N));
}

// JSON has no NaN: an unknown value is null.
nlohmann::ordered_json number_or_null(double v) {
  return std::isnan(v) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(v);
}

}  // namespace

nlohmann::ordered_json status_to_json(const spray_rig_Status& s) {
  nlohmann::ordered_json j;
  j["rig_id"] = str(s.rig_id);
  j["t_s"] = static_cast<double>(s.t_ns) * 1e-9;
  j["state"] = str(s.state_name);
  j["state_id"] = s.state;
  j["active_faults_mask"] = s.active_faults;
  auto faults = nlohmann::ordered_json::array();
  const std::size_t n = s.fault_count < spray_rig_MAX_FAULTS ? s.fault_count : spray_rig_MAX_FAULTS;
  for (std::size_t i = 0; i < n; ++i)
    faults.push_back({{"name", str(s.faults[i].name)},
                      {"active", s.faults[i].active},
                      {"count", s.faults[i].count}});
  j["faults"] = std::move(faults);
  j["transitions"] = s.transitions;
  j["loop"] = {{"cycles", s.cycles},
               {"overruns", s.overruns},
               {"skipped_cycles", s.skipped_cycles},
               {"latency_p50_us", s.latency_p50_us},
               {"latency_p99_us", s.latency_p99_us},
               {"latency_max_us", s.latency_max_us},
               {"heap_allocations", s.loop_heap_allocations}};
  j["can"] = {{"rx", s.can_rx},
              {"tx", s.can_tx},
              {"tx_dropped", s.can_tx_dropped},
              {"error_frames", s.can_error_frames},
              {"bus_off", s.can_bus_off},
              {"reopens", s.can_reopens},
              {"decode_rejects", s.decode_rejects},
              {"state", s.can_state}};
  j["config_identity"] = str(s.config_identity);
  j["version"] = str(s.version);
  j["operating_point"] = {{"target_rate_lpha", s.target_rate_lpha},
                          {"p_set_bar", s.p_set_bar},
                          {"spray_on", s.spray_on},
                          {"manual_pressure", s.manual_pressure},
                          {"controller", str(s.controller)},
                          {"setpoint_status", s.setpoint_status},
                          {"hold_speed_min_mps", number_or_null(s.hold_speed_min_mps)},
                          {"hold_speed_max_mps", number_or_null(s.hold_speed_max_mps)}};
  j["last_command"] = {{"sequence", s.last_command.sequence_no},
                       {"accepted", s.last_command.accepted},
                       {"reason", str(s.last_command.reason)}};
  // Job totals, from measured quantities, and the speed below which no rate is shown
  j["job"] = {{"area_ha", s.job_area_ha},
              {"volume_l", s.job_volume_l},
              {"spraying_s", s.job_spraying_s},
              {"rate_min_speed_mps", s.rate_min_speed_mps}};
  return j;
}

}  // namespace spray::daemon
