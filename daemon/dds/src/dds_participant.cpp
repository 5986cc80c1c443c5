#include "spray/dds/dds_participant.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>

namespace spray::daemon {
namespace {

// Cyclone allows one explicitly configured domain per id and process, and deleting it deletes
// every participant in it: count its users so the last one deletes it.
struct DomainRegistry {
  struct Entry {
    dds_entity_t domain = 0;
    int users = 0;
  };
  std::mutex mutex;
  std::map<uint32_t, Entry> domains;
};

DomainRegistry& registry() {
  static DomainRegistry r;
  return r;
}

bool valid_interface_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.' || c == ':';
}

}  // namespace

dds_return_t dds_check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw std::runtime_error(fmt::format("{}: {}", what, dds_strretcode(rc)));
  return rc;
}

std::string cyclone_config_xml(std::string_view network_interface) {
  // IFNAMSIZ is 16; restricting the characters also keeps the XML free of escaping issues.
  if (network_interface.empty() || network_interface.size() > 15)
    throw std::invalid_argument(fmt::format(
        "dds.network_interface: '{}' must be 1-15 characters", network_interface));
  for (char c : network_interface)
    if (!valid_interface_char(c))
      throw std::invalid_argument(fmt::format(
          "dds.network_interface: '{}' has a character outside [A-Za-z0-9_.:-]", network_interface));
  const bool loopback = network_interface == "lo";
  std::string xml = fmt::format(
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"{}\"/>"
      "</Interfaces>{}</General>",
      network_interface, loopback ? "<AllowMulticast>false</AllowMulticast>" : "");
  if (loopback)  // platform.md: without ParticipantIndex or Peers nothing is discovered on lo
    xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
           "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
           "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

DdsParticipant::DdsParticipant(uint32_t domain_id, std::string_view network_interface,
                               std::string_view resource_xml)
    : domain_id_(domain_id) {
  if (domain_id > 232)  // RTPS port mapping: 7400 + 250 * domain must fit in 16 bits
    throw std::invalid_argument(fmt::format("dds.domain_id: {} outside [0, 232]", domain_id));
  if (!network_interface.empty() || !resource_xml.empty()) {
    // Cyclone reads a comma-separated list of configurations in order, later ones overriding.
    std::string xml(resource_xml);
    std::string tail;
    if (!network_interface.empty()) {
      tail = cyclone_config_xml(network_interface);
    } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr) {
      tail = uri;  // an explicit domain does not read the environment itself
    }
    if (!tail.empty()) xml += (xml.empty() ? "" : ",") + tail;
    auto& reg = registry();
    std::lock_guard lock(reg.mutex);
    auto& entry = reg.domains[domain_id];
    if (entry.users == 0) {
      const dds_entity_t d = dds_create_domain(domain_id, xml.c_str());
      if (d == DDS_RETCODE_PRECONDITION_NOT_MET) {
        spdlog::warn("dds: domain {} already initialised in this process; configuration for "
                     "interface '{}' not applied", domain_id, network_interface);
      } else {
        entry.domain = dds_check(d, fmt::format("dds: cannot create domain {} on '{}'", domain_id,
                                                network_interface));
      }
    }
    if (entry.domain > 0) {
      ++entry.users;
      explicit_domain_ = true;
    }
  }
  const dds_entity_t p = dds_create_participant(domain_id, nullptr, nullptr);
  if (p < 0) {
    release_domain();
    dds_check(p, fmt::format("dds: cannot create participant in domain {}", domain_id));
  }
  participant_ = p;
}

DdsParticipant::~DdsParticipant() {
  if (participant_ > 0) dds_delete(participant_);
  participant_ = 0;
  release_domain();
}

void DdsParticipant::release_domain() noexcept {
  if (!explicit_domain_) return;
  explicit_domain_ = false;
  auto& reg = registry();
  std::lock_guard lock(reg.mutex);
  auto it = reg.domains.find(domain_id_);
  if (it != reg.domains.end() && --it->second.users <= 0) {
    dds_delete(it->second.domain);
    reg.domains.erase(it);
  }
}

}  // namespace spray::daemon
