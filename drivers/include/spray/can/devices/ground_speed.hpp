#pragma once
// ISO 11783-7 ground speed: PGN 65096 wheel-based, 65097 ground-based, 61474 machine selected,
// used as alternatives in a configured priority order (the highest-priority fresh source wins).
// J1939 ranges are checked (0xFE00-0xFEFF error, 0xFF00-0xFFFF n/a, 0xFB00-0xFDFF reserved;
// 2-bit direction 0b10 error, 0b11 n/a); each PGN is accepted from one source address only (the
// AgOpenGPS task-controller bug: speed from the wrong SA). Reverse gives a negative speed_mps
// and direction Reverse. Constructors are configuration time; the rest is RT-safe.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spray/can/dbc.hpp"
#include "spray/can/devices/decode_result.hpp"
#include "spray/can/signal_codec.hpp"

namespace spray::can {

enum class SpeedSource : uint8_t { WheelBased, GroundBased, MachineSelected };
enum class TravelDirection : uint8_t { Forward, Reverse, Unknown };
const char* to_string(SpeedSource source) noexcept;

struct SpeedSourceConfig {
  SpeedSource source = SpeedSource::WheelBased;
  std::string message;           // DBC message; its PGN identifies the frames
  std::string speed_signal;      // 0.001 m/s per bit, 16 bits
  std::string direction_signal;  // 2-bit direction (00 reverse, 01 forward); empty: none
  int source_address = -1;       // -1: the SA in the DBC id; 0..253: only this SA
  bool accept_any_source = false;
};

struct GroundSpeedConfig {
  // Highest priority first (at most 3). Default: the tractor's own choice, then radar, then wheels.
  std::vector<SpeedSourceConfig> sources = {
      {SpeedSource::MachineSelected, "MachineSelectedSpeed", "MachineSelectedSpeedValue",
       "MachineSelectedSpeedDirection", -1, false},
      {SpeedSource::GroundBased, "GroundBasedSpeedDist", "GroundBasedMachineSpeed", "GroundBasedMachineDirection",
       -1, false},
      {SpeedSource::WheelBased, "WheelBasedSpeedDist", "WheelBasedMachineSpeed", "WheelBasedMachineDirection", -1,
       false},
  };
  int stale_after_ms = 300;        // AgIsoStack++ receivers' timeout
  bool require_direction = false;  // true: direction "not available" is rejected (BadDirection)
};

struct GroundSpeedSample {
  double speed_mps = 0.0;  // negative when reversing
  TravelDirection direction = TravelDirection::Unknown;  // Unknown: sender has no direction (counts as forward)
  SpeedSource source = SpeedSource::WheelBased;
  int64_t timestamp_ns = 0;
  // Machine selected speed only: the tractor's chosen source (ISO 11783-7 PGN 61474 bits 58–60:
  // 0 wheel, 1 ground, 2 navigation, 3 blended, 4 simulated, 7 n/a); -1 for the other PGNs.
  int selected_source = -1;
};

class GroundSpeed {
 public:
  static constexpr std::size_t kMaxSources = 3;

  GroundSpeed(const DbcDatabase& db, const GroundSpeedConfig& config);

  DecodeResult on_frame(const CanFrame& frame) noexcept;
  // The highest-priority source that is fresh at now_ns and whose last frame was valid, or
  // nothing: a source that now sends "not available" or an error is not served from its last
  // good value (a frame from another source address does not count either way).
  std::optional<GroundSpeedSample> latest(int64_t now_ns) const noexcept;
  // The sample of one source if it serves at now_ns (fresh, its last frame valid), as latest().
  std::optional<GroundSpeedSample> fresh_from(SpeedSource source, int64_t now_ns) const noexcept;
  // The last accepted sample of one source, however old.
  std::optional<GroundSpeedSample> latest_from(SpeedSource source) const noexcept;
  int64_t age_ns(int64_t now_ns) const noexcept;  // of the selected source; kNeverNs if none fresh
  bool is_stale(int64_t now_ns) const noexcept { return !latest(now_ns).has_value(); }
  const DecodeCounters& counters() const noexcept { return counters_; }

 private:
  struct Source {
    SpeedSource kind{};
    uint32_t pgn = 0;
    uint8_t source_address = 0;
    bool any_source = false;
    uint8_t dlc = 8;
    SignalRef speed;
    SignalRef direction;  // invalid if none
    SignalRef selected;   // machine selected speed source, invalid if the DBC has none
    std::optional<GroundSpeedSample> latest;
    Freshness fresh;
    bool rejected = false;  // its last frame (from its own address) was not a valid speed
  };
  DecodeResult decode_source(Source& s, const CanFrame& frame) noexcept;
  DecodeResult decode_sample(Source& s, const CanFrame& frame) const noexcept;
  bool serves(const Source& s, int64_t now_ns) const noexcept;

  std::array<Source, kMaxSources> sources_{};
  std::size_t source_count_ = 0;
  int64_t stale_after_ns_;
  bool require_direction_;
  DecodeCounters counters_;
};

// The tractor's side of the bus, for the simulated rig.
class GroundSpeedEmulator {
 public:
  GroundSpeedEmulator(const DbcDatabase& db, const GroundSpeedConfig& config);
  // Speed with sign = direction (0 counts as forward); unused bytes 0xFF (J1939 "not available").
  // NotFinite leaves out untouched; speeds beyond 64.255 m/s are clamped.
  CodecStatus encode(SpeedSource source, double speed_mps, CanFrame& out) const noexcept;
  // Fault injection: raw speed and direction bits as given (e.g. 0xFE00, 0b10).
  CodecStatus encode_bits(SpeedSource source, uint64_t speed_bits, uint64_t direction_bits,
                          CanFrame& out) const noexcept;

 private:
  struct Source {
    SpeedSource kind{};
    MessageRef message;
    SignalRef speed;
    SignalRef direction;
  };
  const Source* find(SpeedSource source) const noexcept;
  std::array<Source, GroundSpeed::kMaxSources> sources_{};
  std::size_t source_count_ = 0;
};

}  // namespace spray::can
