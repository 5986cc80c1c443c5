#pragma once
// Boom section valves node (CANopen): on/off command bitmask (bit 0 = section 1, up to 64) and
// feedback bitmask, with the time since command and feedback disagree. Constructors are
// configuration time (throw std::invalid_argument); on_frame/encode_* are RT-safe.
#include <cstdint>
#include <optional>
#include <string>

#include "spray/can/dbc.hpp"
#include "spray/can/devices/canopen.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

// One bit per section, bit 0 = section 1; the DBC mask signal's length (<= 64) bounds the count.
using SectionBits = uint64_t;
inline constexpr int kMaxSectionBits = 64;

struct SectionValvesConfig {
  int node_id = -1;  // -1: ids as in the DBC; 1..127: COB-IDs re-based on this node
  int section_count = 16;  // 1..64 and at most the mask signals' length
  std::string command_message = "SectionCommand";
  std::string command_signal = "SectionCommandMask";
  std::string feedback_message = "SectionFeedback";
  std::string feedback_signal = "SectionFeedbackMask";
  int feedback_stale_after_ms = 100;  // 5 x the 20 ms cycle
  HeartbeatConfig heartbeat{"SectionHeartbeat", "NmtState", 300};
};

class SectionValves {
 public:
  SectionValves(const DbcDatabase& db, const SectionValvesConfig& config);

  // Bits above section_count are cleared (Clamped). now_ns starts a mismatch if the feedback
  // disagrees with the new command.
  CodecStatus encode_command(SectionBits mask, int64_t now_ns, CanFrame& out) noexcept;
  DecodeResult on_frame(const CanFrame& frame) noexcept;  // feedback and heartbeat
  SectionBits commanded() const noexcept { return commanded_; }
  std::optional<SectionBits> feedback() const noexcept { return feedback_; }
  // Sections whose feedback differs from the command (0 before the first feedback).
  SectionBits mismatch_mask() const noexcept;
  // When command and feedback began to disagree (continuously since), or nothing.
  std::optional<int64_t> mismatch_since_ns() const noexcept { return mismatch_since_; }
  int64_t mismatch_duration_ns(int64_t now_ns) const noexcept;
  int64_t age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  bool is_stale(int64_t now_ns) const noexcept { return fresh_.is_stale(now_ns, stale_after_ns_); }
  const HeartbeatMonitor& heartbeat() const noexcept { return heartbeat_; }
  const DecodeCounters& counters() const noexcept { return counters_; }
  SectionBits valid_mask() const noexcept { return valid_mask_; }

 private:
  void update_mismatch(int64_t now_ns) noexcept;

  MessageRef command_msg_;
  SignalRef command_;
  MessageRef feedback_msg_;
  SignalRef feedback_sig_;
  SectionBits valid_mask_;
  int64_t stale_after_ns_;
  SectionBits commanded_ = 0;
  std::optional<SectionBits> feedback_;
  std::optional<int64_t> mismatch_since_;
  Freshness fresh_;
  HeartbeatMonitor heartbeat_;
  DecodeCounters counters_;
};

// The section node's side of the bus, for the simulated rig.
class SectionValvesEmulator {
 public:
  SectionValvesEmulator(const DbcDatabase& db, const SectionValvesConfig& config);
  DecodeResult on_frame(const CanFrame& frame) noexcept;  // commands
  std::optional<SectionBits> latest_command() const noexcept { return last_command_; }
  int64_t command_age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  CodecStatus encode_feedback(SectionBits mask, CanFrame& out) const noexcept;
  CanFrame encode_heartbeat(NmtState state) const noexcept { return heartbeat_.encode(state); }
  const DecodeCounters& counters() const noexcept { return counters_; }

 private:
  MessageRef command_msg_;
  SignalRef command_;
  MessageRef feedback_msg_;
  SignalRef feedback_sig_;
  SectionBits valid_mask_;
  std::optional<SectionBits> last_command_;
  Freshness fresh_;
  HeartbeatEmitter heartbeat_;
  DecodeCounters counters_;
};

}  // namespace spray::can
