#pragma once
// spray-task's TaskState as the JSON the page's field map reads (/api/task). Pure.
#include <nlohmann/json.hpp>

#include "spray_rig.h"

namespace spray::dashboard {

// age_s: seconds since the sample arrived (the page greys the map when it is stale).
nlohmann::ordered_json task_state_json(const spray_rig_TaskState& s, double age_s);

}  // namespace spray::dashboard
