#pragma once
// Test helper: pins Cyclone to loopback (platform.md) and gives each test process its own domain,
// so DDS tests running in parallel don't see each other's samples.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace spray::daemon::test {

inline constexpr const char* kLoopbackUri =
    "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";

inline uint32_t use_loopback_and_private_domain() {
  setenv("CYCLONEDDS_URI", kLoopbackUri, 1);
  return 100u + static_cast<uint32_t>(getpid()) % 100u;
}

}  // namespace spray::daemon::test
