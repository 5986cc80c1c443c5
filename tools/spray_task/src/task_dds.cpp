#include "spray/task/task_dds.hpp"

#include <cstring>
#include <stdexcept>

namespace spray::task {
namespace {

dds_qos_t* state_qos(int32_t depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

}  // namespace

TaskDds::TaskDds(uint32_t domain_id, const std::string& network_interface)
    : participant_(std::make_unique<daemon::DdsParticipant>(domain_id, network_interface)) {
  const dds_entity_t p = participant_->handle();
  const dds_entity_t t = daemon::dds_check(
      dds_create_topic(p, &spray_rig_TaskState_desc, kTaskStateTopic, nullptr, nullptr), "dds: create topic TaskState");
  dds_qos_t* q = state_qos(1);
  state_writer_ = daemon::dds_check(dds_create_writer(p, t, q, nullptr), "dds: create TaskState writer");
  dds_delete_qos(q);
  // The operator's commands: the same QoS as the daemon's reader (reliable, transient-local).
  const dds_entity_t ct = daemon::dds_check(
      dds_create_topic(p, &spray_rig_Command_desc, "spray_rig/Command", nullptr, nullptr), "dds: create topic Command");
  q = state_qos(16);
  command_reader_ = daemon::dds_check(dds_create_reader(p, ct, q, nullptr), "dds: create Command reader");
  dds_delete_qos(q);
}

TaskDds::~TaskDds() = default;

bool TaskDds::publish(const spray_rig_TaskState& s) { return dds_write(state_writer_, &s) >= 0; }

std::vector<spray_rig_Command> TaskDds::take_operator_commands(const std::string& self_tag) {
  std::vector<spray_rig_Command> out;
  constexpr int kBatch = 16;
  spray_rig_Command samples[kBatch];
  void* ptrs[kBatch];
  dds_sample_info_t infos[kBatch];
  for (int i = 0; i < kBatch; ++i) ptrs[i] = &samples[i];
  while (true) {
    const dds_return_t n = dds_take(command_reader_, ptrs, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i)
      if (infos[i].valid_data && self_tag != std::string(samples[i].controller, strnlen(samples[i].controller, sizeof samples[i].controller)))
        out.push_back(samples[i]);
    if (n < kBatch) break;
  }
  return out;
}

}  // namespace spray::task
