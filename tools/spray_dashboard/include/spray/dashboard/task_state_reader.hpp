#pragma once
// The dashboard's reader of spray-task's "spray_rig/TaskState" (its own participant beside the
// DdsClient's, so that the daemon's topics are untouched). DDS thread only.
#include <dds/dds.h>

#include <memory>
#include <string>

#include "spray/dds/dds_participant.hpp"
#include "spray_rig.h"

namespace spray::dashboard {

inline constexpr const char* kTaskStateTopic = "spray_rig/TaskState";

class TaskStateReader {
 public:
  // rig_id empty: any rig. Throws std::runtime_error when DDS refuses.
  TaskStateReader(uint32_t domain_id, const std::string& network_interface, std::string rig_id);
  ~TaskStateReader();
  TaskStateReader(const TaskStateReader&) = delete;
  TaskStateReader& operator=(const TaskStateReader&) = delete;
  bool take(spray_rig_TaskState& out);  // true when a newer sample was taken

 private:
  std::string rig_id_;
  std::unique_ptr<daemon::DdsParticipant> participant_;
  dds_entity_t reader_ = 0;
};

}  // namespace spray::dashboard
