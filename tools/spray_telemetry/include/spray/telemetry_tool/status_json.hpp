#pragma once
// A Status sample as JSON (spray-telemetry --status-once, --send).
#include <nlohmann/json.hpp>

#include "spray_rig.h"

namespace spray::daemon {

nlohmann::ordered_json status_to_json(const spray_rig_Status& s);

}  // namespace spray::daemon
