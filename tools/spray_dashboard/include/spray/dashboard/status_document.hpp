#pragma once
// /api/status and the stream's "status" event: the Status sample as spray-telemetry prints it
// (status_to_json), plus the set point window when the IDL has it, and what the dashboard itself
// knows (fault history, telemetry age, whether commands are enabled). Pure.
#include <nlohmann/json.hpp>

#include "spray/dashboard/fault_history.hpp"
#include "spray_rig.h"

namespace spray::dashboard {

struct DashboardInfo {
  double telemetry_age_s = -1;   // since the last Telemetry sample; < 0: none yet
  double stale_after_s = 1.0;
  bool commands_enabled = false;
  unsigned sections = 4;
  double stream_hz = 50;
};

nlohmann::ordered_json status_document(const spray_rig_Status& s, const FaultHistory& history,
                                       const DashboardInfo& info);

// Only the dashboard part (also answered before any Status has arrived).
nlohmann::ordered_json dashboard_part(const FaultHistory& history, const DashboardInfo& info);

}  // namespace spray::dashboard
