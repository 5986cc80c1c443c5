#pragma once
// The operator side of the DDS topics (spray-telemetry, tests, fakes): reads Telemetry and Status,
// writes Commands. Not used by the daemon. Not real-time; one thread.
#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "spray/dds/dds_participant.hpp"
#include "spray_rig.h"

namespace spray::daemon {

class DdsClient {
 public:
  struct Options {
    uint32_t domain_id = 0;
    std::string network_interface;  // empty = CYCLONEDDS_URI / default
    std::string rig_id;             // empty = every rig; also the rig Commands are sent to
    bool telemetry = true;
    bool status = true;
    bool commands = false;          // create the Command writer
    uint32_t telemetry_depth = 256; // reader history: bursts between takes are not lost
  };

  explicit DdsClient(const Options& options);  // throws std::runtime_error
  ~DdsClient();
  DdsClient(const DdsClient&) = delete;
  DdsClient& operator=(const DdsClient&) = delete;

  // Blocks until Telemetry or Status data is available, or the timeout. True when data is there.
  bool wait_for_data(std::chrono::nanoseconds timeout);

  // Takes every Telemetry sample available (of the wanted rig) into out (cleared first); with
  // source_time_ns, also each sample's writer timestamp (dds_time(), CLOCK_REALTIME ns).
  std::size_t take_telemetry(std::vector<spray_rig_Telemetry>& out,
                             std::vector<int64_t>* source_time_ns = nullptr);
  // Takes every Status available; returns the newest one of the wanted rig, if any.
  std::optional<spray_rig_Status> take_status();

  // Writes one Command to options.rig_id (reliable, transient-local: it reaches a reader that is
  // still being discovered, as long as this client lives). False on a DDS error.
  bool send_command(const spray_rig_Command& command);
  uint32_t command_readers() const;

 private:
  bool wanted(const char* rig_id) const;

  Options options_;
  std::unique_ptr<DdsParticipant> participant_;
  dds_entity_t telemetry_reader_ = 0, status_reader_ = 0, command_writer_ = 0;
  dds_entity_t waitset_ = 0;
};

}  // namespace spray::daemon
