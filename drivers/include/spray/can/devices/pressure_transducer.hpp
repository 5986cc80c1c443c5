#pragma once
// CiA 404 pressure transducer (e.g. WIKA D-2x-9): TPDO1 process value + NMT heartbeat.
// The layout is the DBC's: REAL32 (0x6130, SIG_VALTYPE_ 1), INT32 with decimal digits (0x2090,
// factor 0.01 for 2 digits) or any other signal. Constructors are configuration time (throw
// std::invalid_argument naming the parameter); on_frame and encode_* are RT-safe.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spray/can/dbc.hpp"
#include "spray/can/devices/canopen.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

enum class PressureUnit : uint8_t { FromDbc, Bar, MilliBar, KPa, MPa, Pa, Psi };

// Factor to bar; FromDbc is not a unit (returns 0).
double to_bar_factor(PressureUnit unit) noexcept;
// "bar", "mbar", "kPa", "MPa", "Pa", "psi" (case-insensitive); throws std::invalid_argument.
PressureUnit parse_pressure_unit(const std::string& text);

struct PressureTransducerConfig {
  std::string pdo_message = "PressureTransducerTPDO1";
  std::string pressure_signal = "PressureValue";
  int node_id = -1;  // -1: ids as in the DBC; 1..127: COB-IDs re-based on this node
  PressureUnit unit = PressureUnit::FromDbc;  // unit of the signal's physical value
  double min_valid_bar = -1.0;  // readings outside [min, max] are rejected as OutOfRange
  double max_valid_bar = 40.0;
  // Raw integer codes the device sends instead of a value when faulty (at most 4); none by
  // default, because the datasheets at hand name none.
  std::vector<int64_t> error_raw_values;
  int stale_after_ms = 20;  // 20 missed 1 ms PDOs
  HeartbeatConfig heartbeat{"PressureTransducerHeartbeat", "NmtState", 300};
};

struct PressureSample {
  double pressure_bar = 0.0;
  int64_t timestamp_ns = 0;
};

class PressureTransducer {
 public:
  PressureTransducer(const DbcDatabase& db, const PressureTransducerConfig& config);

  // PDO and heartbeat frames; everything else is NotMine.
  DecodeResult on_frame(const CanFrame& frame) noexcept;
  // Last accepted sample, however old.
  std::optional<PressureSample> latest() const noexcept { return latest_; }
  int64_t age_ns(int64_t now_ns) const noexcept { return fresh_.age_ns(now_ns); }
  bool is_stale(int64_t now_ns) const noexcept { return fresh_.is_stale(now_ns, stale_after_ns_); }
  const HeartbeatMonitor& heartbeat() const noexcept { return heartbeat_; }
  const DecodeCounters& counters() const noexcept { return counters_; }  // PDO and heartbeat frames
  const MessageRef& pdo_message() const noexcept { return pdo_; }

 private:
  DecodeResult on_pdo(const CanFrame& frame) noexcept;

  MessageRef pdo_;
  SignalRef pressure_;
  double to_bar_ = 1.0;
  double min_valid_bar_;
  double max_valid_bar_;
  std::array<int64_t, 4> error_codes_{};
  std::size_t error_code_count_ = 0;
  int64_t stale_after_ns_;
  std::optional<PressureSample> latest_;
  Freshness fresh_;
  HeartbeatMonitor heartbeat_;
  DecodeCounters counters_;
};

// The transducer's side of the bus, for the simulated rig.
class PressureTransducerEmulator {
 public:
  PressureTransducerEmulator(const DbcDatabase& db, const PressureTransducerConfig& config);
  // bar -> the signal's unit -> raw. NotFinite leaves out untouched; for fault injection of a NaN
  // REAL32 use encode_pdo_bits.
  CodecStatus encode_pdo(double pressure_bar, CanFrame& out) const noexcept;
  CanFrame encode_pdo_bits(uint64_t raw_bits) const noexcept;
  CanFrame encode_heartbeat(NmtState state) const noexcept { return heartbeat_.encode(state); }
  const MessageRef& pdo_message() const noexcept { return pdo_; }

 private:
  MessageRef pdo_;
  SignalRef pressure_;
  double to_bar_ = 1.0;
  HeartbeatEmitter heartbeat_;
};

}  // namespace spray::can
