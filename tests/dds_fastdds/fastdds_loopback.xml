<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.x participant that finds spray-rigd when the daemon runs with
     dds.interface = "lo" (Cyclone: unicast only, peer 127.0.0.1). Usable as is by ROS 2:
     FASTRTPS_DEFAULT_PROFILES_FILE=this-file (the profile is the default one). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- UDP on loopback only: no shared-memory transport (Cyclone does not speak it) and no
           locators the loopback-bound daemon cannot reach. -->
      <transport_descriptor>
        <transport_id>spray_rig_udp_lo</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="spray_rig_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>spray_rig_udp_lo</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- The daemon sends no multicast on lo: announce ourselves to it by unicast. -->
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
