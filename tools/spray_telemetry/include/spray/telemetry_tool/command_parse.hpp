#pragma once
// `spray-telemetry --send KIND VALUE` → an OperatorCommand. Throws std::invalid_argument with a
// message naming the kind and the accepted values.
#include <string_view>

#include "spray/daemon/telemetry_types.hpp"

namespace spray::daemon {

// Kinds: target-rate <L/ha>, spray on|off, controller <name>, manual-pressure <bar>,
// auto-rate on|off, sections <mask: decimal, 0x hex or 0b binary>. The sequence is left 0.
OperatorCommand parse_command(std::string_view kind, std::string_view value);

}  // namespace spray::daemon
