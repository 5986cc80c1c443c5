#include "spray/dds/coverage_share.hpp"

#include <array>

namespace spray::daemon {
namespace {
dds_qos_t* coverage_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  return q;
}
constexpr int kBatch = 32;
}  // namespace

CoverageShare::CoverageShare(uint32_t domain_id, std::string_view network_interface, std::string_view resource_xml)
    : participant_(std::make_unique<DdsParticipant>(domain_id, network_interface, resource_xml)) {
  const dds_entity_t p = participant_->handle();
  const dds_entity_t t = dds_check(dds_create_topic(p, &spray_rig_Coverage_desc, kCoverageTopic, nullptr, nullptr),
                                   "dds: create topic Coverage");
  dds_qos_t* q = coverage_qos();
  writer_ = dds_create_writer(p, t, q, nullptr);
  reader_ = dds_create_reader(p, t, q, nullptr);
  dds_delete_qos(q);
  dds_check(writer_, "dds: create Coverage writer");
  dds_check(reader_, "dds: create Coverage reader");
}

CoverageShare::~CoverageShare() = default;

bool CoverageShare::publish(const spray_rig_Coverage& s) noexcept { return dds_write(writer_, &s) >= 0; }

std::size_t CoverageShare::take(std::vector<spray_rig_Coverage>& out) {
  std::array<spray_rig_Coverage, kBatch> samples{};
  std::array<void*, kBatch> ptrs{};
  std::array<dds_sample_info_t, kBatch> infos{};
  for (int i = 0; i < kBatch; ++i) ptrs[static_cast<std::size_t>(i)] = &samples[static_cast<std::size_t>(i)];
  std::size_t got = 0;
  for (;;) {
    const dds_return_t n = dds_take(reader_, ptrs.data(), infos.data(), kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i)
      if (infos[static_cast<std::size_t>(i)].valid_data) {
        out.push_back(samples[static_cast<std::size_t>(i)]);
        ++got;
      }
    if (n < kBatch) break;
  }
  return got;
}

uint32_t CoverageShare::matched_writers() const noexcept {
  dds_subscription_matched_status_t st{};
  return dds_get_subscription_matched_status(reader_, &st) == DDS_RETCODE_OK ? st.current_count : 0u;
}

bool CoverageShare::wait_for_acks(double timeout_s) noexcept {
  return dds_wait_for_acks(writer_, static_cast<dds_duration_t>(timeout_s * 1e9)) == DDS_RETCODE_OK;
}

}  // namespace spray::daemon
