#pragma once
// The small CAN driver interface (after AgIsoStack++'s hardware_integration): SocketCAN and an
// in-process virtual bus implement it. Knows nothing of devices or control laws.
// RT contract: send() and receive() never block and never allocate.
#include <cstddef>
#include <cstdint>
#include <span>

#include "spray/can/can_frame.hpp"

namespace spray::can {

struct CanBusStats {
  uint64_t rx_frames = 0;
  uint64_t tx_frames = 0;
  uint64_t tx_dropped = 0;        // ENOBUFS / queue full: frame dropped, never retried
  uint64_t rx_overflow = 0;       // frames the kernel or queue dropped before we read them
  uint64_t error_frames = 0;
  uint64_t bus_off = 0;
  uint64_t error_passive = 0;
  uint64_t controller_errors = 0;
  uint64_t protocol_errors = 0;
  uint64_t reopens = 0;           // interface went down/up and the socket was reopened
};

enum class BusState : uint8_t { Active, ErrorWarning, ErrorPassive, BusOff, Down };

enum class SendResult : uint8_t { Ok, Dropped, Down };

class CanBus {
 public:
  virtual ~CanBus() = default;
  // Queue one frame for transmission. Never blocks; a full queue drops the frame (counted).
  virtual SendResult send(const CanFrame& frame) = 0;
  // Move up to out.size() pending frames into out; returns how many. Never blocks.
  virtual std::size_t receive(std::span<CanFrame> out) = 0;
  virtual BusState state() const = 0;
  virtual const CanBusStats& stats() const = 0;
  // Called once per cycle outside the hot path of decoding: detects link down/up, reopens.
  virtual void service(int64_t now_ns) { (void)now_ns; }
};

}  // namespace spray::can
