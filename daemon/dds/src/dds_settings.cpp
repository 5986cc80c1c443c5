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

std::string cyclone_resource_xml(std::size_t thread_stack_bytes) {
  // Cyclone 0.10.2's threads with this configuration (it refuses names it does not know, and
  // "recvUC"/"recvMC" exist only with MultipleReceiveThreads): garbage collector, the two
  // delivery queues, timed events, and the receive thread.
  static constexpr const char* kThreads[] = {"gc", "dq.builtins", "dq.user", "tev", "recv"};
  std::string xml = "<CycloneDDS><Domain id=\"any\"><Threads>";
  for (const char* t : kThreads)
    xml += fmt::format("<Thread name=\"{}\"><StackSize>{}B</StackSize></Thread>", t,
                       thread_stack_bytes);
  // Our samples are < 1 KiB and discovery messages a few KiB: a 128 KiB buffer in 32 KiB chunks
  // (a chunk holds at least one 14 720-byte datagram, Cyclone's MaxMessageSize) is ample, and one
  // receive thread serves the few sockets a rig participant has.
  xml += "</Threads><Sizing><ReceiveBufferSize>128KiB</ReceiveBufferSize>"
         "<ReceiveBufferChunkSize>32KiB</ReceiveBufferChunkSize></Sizing>"
         "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal>"
         "</Domain></CycloneDDS>";
  return xml;
}

}  // namespace spray::daemon
