#include "spray/dds/dds_client.hpp"

#include <array>
#include <stdexcept>
#include <string_view>

#include "spray/dds/dds_bridge.hpp"
#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPtr qos(dds_reliability_kind_t rel, dds_durability_kind_t dur, int32_t depth) {
  QosPtr q(dds_create_qos());
  if (!q) throw std::runtime_error("dds: cannot allocate QoS");
  dds_qset_reliability(q.get(), rel, DDS_MSECS(100));
  dds_qset_durability(q.get(), dur);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

constexpr std::size_t kBatch = 64;

}  // namespace

DdsClient::DdsClient(const Options& options) : options_(options) {
  if (options_.rig_id.size() >= sizeof(spray_rig_ShortName))
    throw std::invalid_argument("rig id: longer than 23 characters");
  participant_ = std::make_unique<DdsParticipant>(options_.domain_id, options_.network_interface);
  const dds_entity_t p = participant_->handle();
  waitset_ = dds_check(dds_create_waitset(p), "dds: create waitset");
  if (options_.telemetry) {
    const dds_entity_t t = dds_check(
        dds_create_topic(p, &spray_rig_Telemetry_desc, kTelemetryTopic, nullptr, nullptr),
        "dds: create topic Telemetry");
    const auto depth = static_cast<int32_t>(options_.telemetry_depth == 0 ? 1 : options_.telemetry_depth);
    telemetry_reader_ = dds_check(
        dds_create_reader(p, t, qos(DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE, depth).get(),
                          nullptr),
        "dds: create Telemetry reader");
    const dds_entity_t cond =
        dds_check(dds_create_readcondition(telemetry_reader_, DDS_ANY_STATE), "dds: readcondition");
    dds_check(dds_waitset_attach(waitset_, cond, 0), "dds: waitset attach");
  }
  if (options_.status) {
    const dds_entity_t t =
        dds_check(dds_create_topic(p, &spray_rig_Status_desc, kStatusTopic, nullptr, nullptr),
                  "dds: create topic Status");
    status_reader_ = dds_check(
        dds_create_reader(p, t,
                          qos(DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, 1).get(),
                          nullptr),
        "dds: create Status reader");
    const dds_entity_t cond =
        dds_check(dds_create_readcondition(status_reader_, DDS_ANY_STATE), "dds: readcondition");
    dds_check(dds_waitset_attach(waitset_, cond, 1), "dds: waitset attach");
  }
  if (options_.commands) {
    const dds_entity_t t =
        dds_check(dds_create_topic(p, &spray_rig_Command_desc, kCommandTopic, nullptr, nullptr),
                  "dds: create topic Command");
    command_writer_ = dds_check(
        dds_create_writer(p, t,
                          qos(DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, 1).get(),
                          nullptr),
        "dds: create Command writer");
  }
}

DdsClient::~DdsClient() = default;

bool DdsClient::wanted(const char* rig_id) const {
  return options_.rig_id.empty() || bounded_view(rig_id, sizeof(spray_rig_ShortName)) == options_.rig_id;
}

bool DdsClient::wait_for_data(std::chrono::nanoseconds timeout) {
  std::array<dds_attach_t, 2> triggered{};
  return dds_waitset_wait(waitset_, triggered.data(), triggered.size(), timeout.count()) > 0;
}

std::size_t DdsClient::take_telemetry(std::vector<spray_rig_Telemetry>& out,
                                      std::vector<int64_t>* source_time_ns) {
  out.clear();
  if (source_time_ns) source_time_ns->clear();
  if (telemetry_reader_ <= 0) return 0;
  std::array<spray_rig_Telemetry, kBatch> samples{};
  std::array<void*, kBatch> ptrs{};
  std::array<dds_sample_info_t, kBatch> infos{};
  for (std::size_t i = 0; i < kBatch; ++i) ptrs[i] = &samples[i];
  for (;;) {
    const dds_return_t n = dds_take(telemetry_reader_, ptrs.data(), infos.data(), kBatch, kBatch);
    if (n <= 0) break;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      if (!infos[i].valid_data || !wanted(samples[i].rig_id)) continue;
      out.push_back(samples[i]);
      if (source_time_ns) source_time_ns->push_back(infos[i].source_timestamp);
    }
    if (static_cast<std::size_t>(n) < kBatch) break;
  }
  return out.size();
}

std::optional<spray_rig_Status> DdsClient::take_status() {
  if (status_reader_ <= 0) return std::nullopt;
  std::optional<spray_rig_Status> newest;
  constexpr std::size_t kStatusBatch = 8;
  std::array<spray_rig_Status, kStatusBatch> samples{};
  std::array<void*, kStatusBatch> ptrs{};
  std::array<dds_sample_info_t, kStatusBatch> infos{};
  for (std::size_t i = 0; i < kStatusBatch; ++i) ptrs[i] = &samples[i];
  for (;;) {
    const dds_return_t n =
        dds_take(status_reader_, ptrs.data(), infos.data(), kStatusBatch, kStatusBatch);
    if (n <= 0) break;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
      if (infos[i].valid_data && wanted(samples[i].rig_id)) newest = samples[i];
    if (static_cast<std::size_t>(n) < kStatusBatch) break;
  }
  return newest;
}

bool DdsClient::send_command(const spray_rig_Command& command) {
  if (command_writer_ <= 0) return false;
  spray_rig_Command c = command;
  copy_bounded(c.rig_id, options_.rig_id);
  return dds_write(command_writer_, &c) >= 0;
}

uint32_t DdsClient::command_readers() const {
  dds_publication_matched_status_t st{};
  if (command_writer_ <= 0 || dds_get_publication_matched_status(command_writer_, &st) < 0)
    return 0;
  return st.current_count;
}

}  // namespace spray::daemon
