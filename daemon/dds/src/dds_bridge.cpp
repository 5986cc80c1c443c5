#include "spray/dds/dds_bridge.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <string>

#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPtr make_qos() {
  QosPtr q(dds_create_qos());
  if (!q) throw std::runtime_error("dds: cannot allocate QoS");
  return q;
}

// Plain XCDR1, said explicitly: it is what Cyclone 0.10 picks for these @final types anyway, and
// the only encoding Fast DDS 2.x (ROS 2's default middleware) reads (docs/dds-interop.md).
void set_xcdr1(dds_qos_t* q) {
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
}

// Telemetry: newest sample wins, never blocks the io thread.
QosPtr telemetry_writer_qos() {
  auto q = make_qos();
  set_xcdr1(q.get());
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

// Status: late joiners need RELIABLE + TRANSIENT_LOCAL + KEEP_LAST 1 on both sides (platform.md).
QosPtr status_writer_qos() {
  auto q = make_qos();
  set_xcdr1(q.get());
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

// Commands: transient-local so one written before discovery completes still arrives; bounded
// so a flood cannot grow the reader without limit.
QosPtr command_reader_qos() {
  auto q = make_qos();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 16);
  dds_qset_resource_limits(q.get(), 64, 8, 16);
  return q;
}

std::string identity_for_status(const std::string& s) {
  constexpr std::size_t kMax = sizeof(spray_rig_Status{}.config_identity) - 1;
  if (s.size() <= kMax) return s;
  return "..." + s.substr(s.size() - (kMax - 3));  // keep the tail: it carries the hash
}

}  // namespace

DdsBridge::DdsBridge(const DdsSettings& settings) : settings_(settings) {
  validate(settings_);
  settings_.config_identity = identity_for_status(settings_.config_identity);
  telemetry_period_ns_ = std::llround(1e9 / settings_.telemetry_rate_hz);
  participant_ = std::make_unique<DdsParticipant>(
      settings_.domain_id, settings_.network_interface,
      settings_.thread_stack_bytes > 0 ? cyclone_resource_xml(settings_.thread_stack_bytes)
                                       : std::string());
  const dds_entity_t p = participant_->handle();

  const dds_entity_t telemetry_topic = dds_check(
      dds_create_topic(p, &spray_rig_Telemetry_desc, kTelemetryTopic, nullptr, nullptr),
      "dds: create topic Telemetry");
  const dds_entity_t status_topic =
      dds_check(dds_create_topic(p, &spray_rig_Status_desc, kStatusTopic, nullptr, nullptr),
                "dds: create topic Status");
  telemetry_writer_ =
      dds_check(dds_create_writer(p, telemetry_topic, telemetry_writer_qos().get(), nullptr),
                "dds: create Telemetry writer");
  status_writer_ = dds_check(
      dds_create_writer(p, status_topic, status_writer_qos().get(), nullptr),
      "dds: create Status writer");

  // One key (the rig id) per topic, registered once (platform.md). Measured with Cyclone 0.10.2:
  // 4 allocations per keyed write remain (serdata, buffers), hence a non-RT publishing thread.
  copy_bounded(telemetry_sample_.rig_id, settings_.rig_id);
  copy_bounded(status_sample_.rig_id, settings_.rig_id);
  dds_instance_handle_t handle = 0;
  dds_check(dds_register_instance(telemetry_writer_, &handle, &telemetry_sample_),
            "dds: register Telemetry instance");
  dds_check(dds_register_instance(status_writer_, &handle, &status_sample_),
            "dds: register Status instance");

  if (settings_.commands_enabled) {
    const dds_entity_t command_topic = dds_check(
        dds_create_topic(p, &spray_rig_Command_desc, kCommandTopic, nullptr, nullptr),
        "dds: create topic Command");
    command_reader_ = dds_check(
        dds_create_reader(p, command_topic, command_reader_qos().get(), nullptr),
        "dds: create Command reader");
    for (std::size_t i = 0; i < kCommandBatch; ++i) command_ptrs_[i] = &command_samples_[i];
    // wait_for_commands: triggered while any sample (valid or not) is in the reader.
    command_waitset_ = dds_check(dds_create_waitset(p), "dds: create Command waitset");
    command_condition_ = dds_check(dds_create_readcondition(command_reader_, DDS_ANY_STATE),
                                   "dds: create Command read condition");
    dds_check(dds_waitset_attach(command_waitset_, command_condition_, 0),
              "dds: attach the Command read condition");
  }
  spdlog::info("dds: rig '{}' on domain {} ({}), telemetry <= {} Hz, commands {}",
               settings_.rig_id, settings_.domain_id,
               settings_.network_interface.empty() ? std::string("CYCLONEDDS_URI/default")
                                                   : "interface " + settings_.network_interface,
               settings_.telemetry_rate_hz, settings_.commands_enabled ? "enabled" : "disabled");
}

DdsBridge::~DdsBridge() = default;  // deleting the participant deletes its writers and reader

bool DdsBridge::publish_telemetry(const TelemetrySample& sample) noexcept {
  // One sample per period, judged by loop time; due advances by whole periods so the mean rate
  // is exact even when samples come jittered or faster than the period.
  const int64_t tolerance_ns = telemetry_period_ns_ / 4;
  const bool restarted =  // loop time went back (simulation restart): start over
      telemetry_started_ && sample.t_ns < telemetry_due_ns_ - 2 * telemetry_period_ns_;
  if (telemetry_started_ && !restarted && sample.t_ns < telemetry_due_ns_ - tolerance_ns) {
    ++counters_.telemetry_thinned;
    return true;
  }
  if (telemetry_started_ && !restarted && sample.t_ns - telemetry_due_ns_ < telemetry_period_ns_)
    telemetry_due_ns_ += telemetry_period_ns_;
  else
    telemetry_due_ns_ = sample.t_ns + telemetry_period_ns_;  // first sample, gap or time reset
  telemetry_started_ = true;

  to_dds(sample, settings_.rig_id, telemetry_sample_);
  if (dds_write(telemetry_writer_, &telemetry_sample_) < 0) {
    ++counters_.telemetry_failed;
    return false;
  }
  ++counters_.telemetry_written;
  return true;
}

bool DdsBridge::publish_status(const StatusSnapshot& snapshot) noexcept {
  to_dds(snapshot, {settings_.rig_id, settings_.config_identity, settings_.version},
         status_sample_);
  if (dds_write(status_writer_, &status_sample_) < 0) {
    ++counters_.status_failed;
    return false;
  }
  ++counters_.status_written;
  return true;
}

std::size_t DdsBridge::take_commands(std::vector<OperatorCommand>& out) noexcept {
  if (command_reader_ <= 0) return 0;
  std::size_t taken = 0;
  for (;;) {
    const dds_return_t n = dds_take(command_reader_, command_ptrs_.data(), command_infos_.data(),
                                    kCommandBatch, kCommandBatch);
    if (n <= 0) break;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      if (!command_infos_[i].valid_data) continue;  // e.g. a sender went away
      const auto& c = command_samples_[i];
      const std::string_view rig = bounded_view(c.rig_id, sizeof c.rig_id);
      if (!rig.empty() && rig != settings_.rig_id) {
        ++counters_.commands_other_rig;
        continue;
      }
      OperatorCommand cmd;
      from_dds(c, cmd);
      try {
        out.push_back(cmd);
      } catch (...) {  // out of memory in the caller's vector: drop, never throw
        return taken;
      }
      ++taken;
      ++counters_.commands_taken;
    }
    if (static_cast<std::size_t>(n) < kCommandBatch) break;
  }
  return taken;
}

bool DdsBridge::wait_for_commands(int64_t timeout_ns) noexcept {
  if (command_waitset_ <= 0) return false;
  if (timeout_ns <= 0) return true;
  return dds_waitset_wait(command_waitset_, nullptr, 0, timeout_ns) >= 0;
}

uint32_t DdsBridge::telemetry_readers() const noexcept {
  dds_publication_matched_status_t st{};
  return dds_get_publication_matched_status(telemetry_writer_, &st) < 0 ? 0 : st.current_count;
}

uint32_t DdsBridge::status_readers() const noexcept {
  dds_publication_matched_status_t st{};
  return dds_get_publication_matched_status(status_writer_, &st) < 0 ? 0 : st.current_count;
}

}  // namespace spray::daemon
