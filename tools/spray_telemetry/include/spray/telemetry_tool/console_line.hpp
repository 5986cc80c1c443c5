#pragma once
// The live view's one-line summary of the newest Telemetry and Status.
#include <optional>
#include <string>

#include "spray_rig.h"

namespace spray::daemon {

// e.g. "rig-a spraying p=3.01/3.00 bar v=2.00 m/s rate=200/200 L/ha ctl=smc2 faults=none |
// loop cyc=8000 ovr=0 p99=41us alloc=0 | rx=12 Hz". Parts without data are shown as "-".
std::string format_console_line(const std::optional<spray_rig_Telemetry>& t,
                                const std::optional<spray_rig_Status>& s, double telemetry_rate_hz);

}  // namespace spray::daemon
