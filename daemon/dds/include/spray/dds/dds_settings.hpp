#pragma once
// Start-up settings of the daemon's DDS side ([dds] table of the rig config). Config-time only.
#include <cstdint>
#include <string>

namespace spray::daemon {

struct DdsSettings {
  bool enabled = false;
  uint32_t domain_id = 0;
  // Empty: honour CYCLONEDDS_URI (or Cyclone's default). Otherwise the participant is pinned to
  // this interface; "lo" also turns multicast off and peers with 127.0.0.1 (loopback discovery).
  std::string network_interface;
  double telemetry_rate_hz = 100.0;  // upper bound; samples are thinned by their loop time
  std::string rig_id = "rig-a";      // Telemetry/Status key; Commands for other rigs are ignored
  bool commands_enabled = false;     // create the Command reader at all
  std::string config_identity;       // published in Status (ConfigDocument::identity())
  std::string version;               // published in Status
};

// Throws std::invalid_argument naming the offending field ("dds.domain_id: ...").
void validate(const DdsSettings& settings);

}  // namespace spray::daemon
