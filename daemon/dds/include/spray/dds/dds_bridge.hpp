#pragma once
// The daemon's DDS endpoint: publishes Telemetry and Status, takes operator Commands. Created at
// start-up; its methods are called from ONE non-real-time thread (the io thread that drains the
// loop's queues). The real-time loop never calls DDS.
#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "spray/daemon/telemetry_types.hpp"
#include "spray/dds/dds_participant.hpp"
#include "spray/dds/dds_settings.hpp"
#include "spray_rig.h"

namespace spray::daemon {

inline constexpr const char* kTelemetryTopic = "spray_rig/Telemetry";
inline constexpr const char* kStatusTopic = "spray_rig/Status";
inline constexpr const char* kCommandTopic = "spray_rig/Command";

class DdsBridge {
 public:
  struct Counters {
    uint64_t telemetry_written = 0, telemetry_thinned = 0, telemetry_failed = 0;
    uint64_t status_written = 0, status_failed = 0;
    uint64_t commands_taken = 0, commands_other_rig = 0;
  };

  // Validates the settings (std::invalid_argument), creates participant, topics, writers (and the
  // Command reader when commands_enabled) and registers the instances (Cyclone then skips the
  // per-write instance lookup; its dds_write still allocates 4 times per sample, measured).
  // Throws std::runtime_error when Cyclone refuses. `settings.enabled` is not looked at: the
  // caller decides whether to create a bridge.
  explicit DdsBridge(const DdsSettings& settings);
  ~DdsBridge();
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  // Publishes at most telemetry_rate_hz, judged by the sample's own t_ns (one sample per period;
  // the others are counted as thinned). Returns false only on a DDS error.
  bool publish_telemetry(const TelemetrySample& sample) noexcept;
  bool publish_status(const StatusSnapshot& snapshot) noexcept;

  // Non-blocking: appends the commands received since the last call that are addressed to this
  // rig (or to any rig) and returns how many. Empty when commands are disabled.
  std::size_t take_commands(std::vector<OperatorCommand>& out) noexcept;

  // Sleeps until a Command is waiting to be taken or timeout_ns passed, whichever is first
  // (a Cyclone waitset on the Command reader): the io thread sleeps between drains yet hands an
  // operator's command on at once. False, at once, without a Command reader (commands disabled)
  // or on a DDS error: the caller sleeps instead.
  bool wait_for_commands(int64_t timeout_ns) noexcept;

  // Number of matched remote/local readers of each topic (diagnostics, tests).
  uint32_t telemetry_readers() const noexcept;
  uint32_t status_readers() const noexcept;

  const Counters& counters() const noexcept { return counters_; }
  const DdsSettings& settings() const noexcept { return settings_; }

 private:
  static constexpr std::size_t kCommandBatch = 16;

  DdsSettings settings_;
  std::unique_ptr<DdsParticipant> participant_;
  dds_entity_t telemetry_writer_ = 0, status_writer_ = 0, command_reader_ = 0;
  int64_t telemetry_period_ns_ = 0;
  int64_t telemetry_due_ns_ = 0;
  bool telemetry_started_ = false;
  spray_rig_Telemetry telemetry_sample_{};
  spray_rig_Status status_sample_{};
  std::array<spray_rig_Command, kCommandBatch> command_samples_{};
  std::array<void*, kCommandBatch> command_ptrs_{};
  std::array<dds_sample_info_t, kCommandBatch> command_infos_{};
  Counters counters_{};
  dds_entity_t command_waitset_ = 0, command_condition_ = 0;  // wait_for_commands
};

}  // namespace spray::daemon
