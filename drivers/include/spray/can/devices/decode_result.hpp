#pragma once
// What a device codec did with one received frame, and per-result counters. RT-safe.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace spray::can {

enum class DecodeResult : uint8_t {
  Accepted,        // decoded and stored
  NotMine,         // another id (or an error frame): ignored
  WrongDlc,        // the frame's DLC differs from the DBC's
  NotFinite,       // NaN or infinite float value
  OutOfRange,      // outside the configured/valid range (J1939: reserved codes)
  ErrorIndicator,  // the sender flags an error (J1939 0xFExx, configured error code)
  NotAvailable,    // J1939 "not available" (0xFFxx)
  WrongSource,     // J1939 source address not the configured one
  BadDirection,    // J1939 2-bit direction reports an error (or n/a when a direction is required)
  MuxMismatch,     // multiplexed frame for another multiplexer value
};
inline constexpr std::size_t kDecodeResultCount = 10;

const char* to_string(DecodeResult result) noexcept;

class DecodeCounters {
 public:
  void count(DecodeResult r) noexcept { ++counts_[static_cast<std::size_t>(r)]; }
  uint64_t get(DecodeResult r) const noexcept { return counts_[static_cast<std::size_t>(r)]; }
  uint64_t rejected() const noexcept;  // everything but Accepted and NotMine
  void reset() noexcept { counts_.fill(0); }

 private:
  std::array<uint64_t, kDecodeResultCount> counts_{};
};

// "Never received": the age of data that has not arrived yet.
inline constexpr int64_t kNeverNs = std::numeric_limits<int64_t>::max();

// Time of the last accepted frame. Times are the frames' timestamp_ns (CLOCK_MONOTONIC): the
// bus must stamp received frames, and now_ns must come from the same clock.
class Freshness {
 public:
  void mark(int64_t t_ns) noexcept {
    last_ns_ = t_ns;
    seen_ = true;
  }
  bool seen() const noexcept { return seen_; }
  int64_t last_ns() const noexcept { return last_ns_; }
  // kNeverNs before the first frame; never negative.
  int64_t age_ns(int64_t now_ns) const noexcept {
    if (!seen_) return kNeverNs;
    return now_ns > last_ns_ ? now_ns - last_ns_ : 0;
  }
  bool is_stale(int64_t now_ns, int64_t timeout_ns) const noexcept { return age_ns(now_ns) > timeout_ns; }

 private:
  int64_t last_ns_ = 0;
  bool seen_ = false;
};

inline constexpr int64_t ms_to_ns(int64_t ms) noexcept { return ms * 1'000'000; }

}  // namespace spray::can
