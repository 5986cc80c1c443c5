#include "spray/dds/dds_participant.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "spray/dds/dds_settings.hpp"

namespace spray::daemon {
namespace {

bool contains(const std::string& s, std::string_view part) { return s.find(part) != std::string::npos; }

TEST(CycloneConfigXml, PinsInterfaceAndUsesUnicastDiscoveryOnLoopback) {
  const std::string lo = cyclone_config_xml("lo");
  EXPECT_TRUE(contains(lo, "<NetworkInterface name=\"lo\"/>"));
  EXPECT_TRUE(contains(lo, "<AllowMulticast>false</AllowMulticast>"));
  EXPECT_TRUE(contains(lo, "<ParticipantIndex>auto</ParticipantIndex>"));
  EXPECT_TRUE(contains(lo, "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"));
  EXPECT_TRUE(contains(lo, "<Peer address=\"127.0.0.1\"/>"));
  const std::string eth = cyclone_config_xml("eth0");
  EXPECT_TRUE(contains(eth, "<NetworkInterface name=\"eth0\"/>"));
  EXPECT_FALSE(contains(eth, "AllowMulticast"));
  EXPECT_FALSE(contains(eth, "Peer"));
}

TEST(CycloneConfigXml, RejectsNamesThatAreNoInterfaceNames) {
  EXPECT_THROW(cyclone_config_xml(""), std::invalid_argument);
  EXPECT_THROW(cyclone_config_xml("eth0\"/><x"), std::invalid_argument);
  EXPECT_THROW(cyclone_config_xml("a_very_long_interface_name"), std::invalid_argument);
}

TEST(DdsSettings, ValidateNamesTheBadField) {
  auto message = [](DdsSettings s) {
    try {
      validate(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DdsSettings ok;
  EXPECT_EQ(message(ok), "no error");
  DdsSettings s = ok;
  s.domain_id = 300;
  EXPECT_EQ(message(s), "dds.domain_id: 300 outside [0, 232]");
  s = ok;
  s.telemetry_rate_hz = 0;
  EXPECT_EQ(message(s), "dds.telemetry_rate_hz: 0 outside (0, 1000]");
  s = ok;
  s.rig_id = "";
  EXPECT_TRUE(contains(message(s), "dds.rig_id"));
  s = ok;
  s.network_interface = "bad name";
  EXPECT_TRUE(contains(message(s), "dds.network_interface"));
  s = ok;
  s.version = std::string(30, 'v');
  EXPECT_TRUE(contains(message(s), "dds.version"));
}

TEST(DdsParticipant, RejectsDomainOutsidePortRange) {
  EXPECT_THROW(DdsParticipant(233, ""), std::invalid_argument);
}

TEST(DdsParticipant, TwoOnTheSameExplicitDomainShareIt) {
  const uint32_t domain = 150;
  {
    DdsParticipant a(domain, "lo");
    DdsParticipant b(domain, "lo");  // same process: attaches to a's domain
    EXPECT_GT(a.handle(), 0);
    EXPECT_GT(b.handle(), 0);
  }
  DdsParticipant c(domain, "lo");  // the last user deleted it: can be created again
  EXPECT_GT(c.handle(), 0);
}

}  // namespace
}  // namespace spray::daemon
