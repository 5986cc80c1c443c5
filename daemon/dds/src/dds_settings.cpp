#include "spray/dds/dds_settings.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "spray/daemon/telemetry_types.hpp"
#include "spray/dds/dds_participant.hpp"

namespace spray::daemon {

void validate(const DdsSettings& s) {
  if (s.domain_id > 232)
    throw std::invalid_argument(fmt::format("dds.domain_id: {} outside [0, 232]", s.domain_id));
  if (!s.network_interface.empty()) (void)cyclone_config_xml(s.network_interface);
  if (!(std::isfinite(s.telemetry_rate_hz) && s.telemetry_rate_hz > 0.0 &&
        s.telemetry_rate_hz <= 1000.0))
    throw std::invalid_argument(
        fmt::format("dds.telemetry_rate_hz: {} outside (0, 1000]", s.telemetry_rate_hz));
  if (s.rig_id.empty() || s.rig_id.size() >= kNameLen)
    throw std::invalid_argument(
        fmt::format("dds.rig_id: '{}' must be 1-{} characters", s.rig_id, kNameLen - 1));
  if (s.version.size() >= kNameLen)
    throw std::invalid_argument(
        fmt::format("dds.version: '{}' longer than {} characters", s.version, kNameLen - 1));
}

}  // namespace spray::daemon
