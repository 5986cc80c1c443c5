#pragma once
// Two sprayers, one field: the "spray_rig/Coverage" topic (spray_rig.idl), written and read by
// each planner (spray-task, the --sim co-simulation's host thread). Reliable, transient-local,
// keep-all, so a planner that joins late gets the job's history from every writer still up.
// Not real-time: one non-RT thread calls it (the loop never does).
#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "spray/dds/dds_participant.hpp"
#include "spray_rig.h"

namespace spray::daemon {

inline constexpr const char* kCoverageTopic = "spray_rig/Coverage";

class CoverageShare {
 public:
  // Throws std::runtime_error when Cyclone refuses.
  CoverageShare(uint32_t domain_id, std::string_view network_interface, std::string_view resource_xml = {});
  ~CoverageShare();
  CoverageShare(const CoverageShare&) = delete;
  CoverageShare& operator=(const CoverageShare&) = delete;

  bool publish(const spray_rig_Coverage& s) noexcept;
  // Appends every sample received since the last call (our own included: the caller drops its
  // echo by rig id); returns how many.
  std::size_t take(std::vector<spray_rig_Coverage>& out);
  uint32_t matched_writers() const noexcept;
  // Waits until every matched reader has acknowledged what was written (or timeout_s).
  bool wait_for_acks(double timeout_s) noexcept;

 private:
  std::unique_ptr<DdsParticipant> participant_;
  dds_entity_t writer_ = 0, reader_ = 0;
};

}  // namespace spray::daemon
