#pragma once
// The body of POST /api/command -> one OperatorCommand. Only types and shape are checked here;
// the ranges (rate window, nozzle pressure window, sections of this boom, controller names) are
// the daemon's CommandValidator's job, so there is one place that decides and one reason shown.
#include <string_view>

#include "spray/daemon/telemetry_types.hpp"

namespace spray::dashboard {

// Exactly one of:
//   {"target_rate_lpha": 250}        {"spray_on": true}          {"sections_mask": 7} or "0x7"
//   {"manual_pressure_bar": 3.0}     {"auto_rate": true}         {"controller": "pi"}
// Throws std::invalid_argument with a message naming the field, e.g.
// "sections_mask: must be an integer in [0, 18446744073709551615] or a "0x" hex string".
// The sequence is left 0.
daemon::OperatorCommand parse_command_request(std::string_view body);

}  // namespace spray::dashboard
