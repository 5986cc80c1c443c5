#include "spray/dashboard/task_state_reader.hpp"

#include <cstring>

namespace spray::dashboard {

TaskStateReader::TaskStateReader(uint32_t domain_id, const std::string& network_interface, std::string rig_id)
    : rig_id_(std::move(rig_id)),
      participant_(std::make_unique<daemon::DdsParticipant>(domain_id, network_interface)) {
  const dds_entity_t p = participant_->handle();
  const dds_entity_t t = daemon::dds_check(
      dds_create_topic(p, &spray_rig_TaskState_desc, kTaskStateTopic, nullptr, nullptr), "dds: create topic TaskState");
  // spray-task's writer: reliable, transient-local, keep-last 1.
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t r = dds_create_reader(p, t, q, nullptr);
  dds_delete_qos(q);
  reader_ = daemon::dds_check(r, "dds: create TaskState reader");
}

TaskStateReader::~TaskStateReader() = default;

bool TaskStateReader::take(spray_rig_TaskState& out) {
  spray_rig_TaskState s;
  void* ptr = &s;
  dds_sample_info_t info;
  bool got = false;
  while (dds_take(reader_, &ptr, &info, 1, 1) > 0) {
    if (!info.valid_data) continue;
    if (!rig_id_.empty() && rig_id_ != std::string(s.rig_id, strnlen(s.rig_id, sizeof s.rig_id))) continue;
    out = s;
    got = true;
  }
  return got;
}

}  // namespace spray::dashboard
