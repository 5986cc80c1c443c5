#pragma once
// spray-task's own DDS entities beside DdsClient's (Telemetry, Status, Command writer): the
// TaskState writer and a Command reader that sees the operator's commands (not our own).
// One thread; not real-time.
#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "spray/dds/dds_participant.hpp"
#include "spray_rig.h"

namespace spray::task {

inline constexpr const char* kTaskStateTopic = "spray_rig/TaskState";

class TaskDds {
 public:
  TaskDds(uint32_t domain_id, const std::string& network_interface);
  ~TaskDds();
  TaskDds(const TaskDds&) = delete;
  TaskDds& operator=(const TaskDds&) = delete;

  bool publish(const spray_rig_TaskState& s);
  // Commands written since the last call by anyone whose controller field is not `self_tag`.
  std::vector<spray_rig_Command> take_operator_commands(const std::string& self_tag);

 private:
  std::unique_ptr<daemon::DdsParticipant> participant_;
  dds_entity_t state_writer_ = 0, command_reader_ = 0;
};

}  // namespace spray::task
