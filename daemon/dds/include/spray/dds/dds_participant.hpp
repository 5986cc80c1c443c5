#pragma once
// A Cyclone DDS domain participant, optionally pinned to one network interface. Shared by the
// daemon's DdsBridge and the operator-side DdsClient. Config-time only (allocates, throws).
#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace spray::daemon {

// Cyclone configuration XML for a participant pinned to `network_interface`; for "lo" also
// unicast loopback discovery (platform.md: ParticipantIndex auto, MaxAutoParticipantIndex 20,
// peer 127.0.0.1). Throws std::invalid_argument for an empty or malformed interface name.
std::string cyclone_config_xml(std::string_view network_interface);

class DdsParticipant {
 public:
  // Empty interface: the domain comes from CYCLONEDDS_URI / Cyclone's defaults.
  // resource_xml (cyclone_resource_xml), if given, is applied first; the interface's XML or
  // CYCLONEDDS_URI then override it.
  // Throws std::runtime_error with Cyclone's error text when the participant can't be created.
  DdsParticipant(uint32_t domain_id, std::string_view network_interface,
                 std::string_view resource_xml = {});
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  dds_entity_t handle() const { return participant_; }
  uint32_t domain_id() const { return domain_id_; }

 private:
  void release_domain() noexcept;

  uint32_t domain_id_;
  bool explicit_domain_ = false;  // holds a reference on a dds_create_domain() domain
  dds_entity_t participant_ = 0;
};

// Throws std::runtime_error "<what>: <Cyclone's text>" when rc < 0; returns rc otherwise.
dds_return_t dds_check(dds_return_t rc, std::string_view what);

}  // namespace spray::daemon
