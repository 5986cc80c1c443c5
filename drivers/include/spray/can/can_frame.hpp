#pragma once
// A CAN 2.0 frame as the drivers and device codecs see it. Plain data, no heap.
#include <array>
#include <cstdint>

namespace spray::can {

struct CanFrame {
  uint32_t id = 0;            // 11- or 29-bit identifier, without flag bits
  bool extended = false;      // 29-bit identifier
  bool error = false;         // error frame (SocketCAN CAN_ERR_FLAG); data holds the error class
  uint8_t dlc = 0;            // 0..8
  std::array<uint8_t, 8> data{};
  int64_t timestamp_ns = 0;   // receive time, CLOCK_MONOTONIC-compatible (0 if unknown)
  bool remote = false;        // remote transmission request (RTR): no data, dlc = requested length
};

}  // namespace spray::can
