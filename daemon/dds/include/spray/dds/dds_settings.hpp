#pragma once
// Start-up settings of the daemon's DDS side ([dds] table of the rig config). Config-time only.
#include <cstddef>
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
  // Stack of each of Cyclone's threads and its receive-buffer sizing (cyclone_resource_xml);
  // 0: Cyclone's defaults (8 MiB stacks, a 1 MiB receive buffer per receive thread).
  std::size_t thread_stack_bytes = 0;
};

// Cyclone XML for a small, bounded footprint: one receive thread instead of three, a 128 KiB
// receive buffer, and an explicit StackSize for every thread Cyclone 0.10 creates. Applied
// before the interface / CYCLONEDDS_URI configuration, which may override any of it.
std::string cyclone_resource_xml(std::size_t thread_stack_bytes);

// Throws std::invalid_argument naming the offending field ("dds.domain_id: ...").
void validate(const DdsSettings& settings);

}  // namespace spray::daemon
