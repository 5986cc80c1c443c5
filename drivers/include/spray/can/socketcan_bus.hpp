#pragma once
// CanBus over a Linux SocketCAN CAN_RAW socket (classic CAN frames).
//
// - Kernel receive filters (CanFilter list); error frames on (CAN_RAW_ERR_FILTER), decoded into
//   CanBusStats and BusState (can_error_frame.hpp); error frames are also returned by receive()
//   with CanFrame::error set.
// - Receive timestamps: SO_TIMESTAMPING software RX stamps (CLOCK_REALTIME in the kernel),
//   shifted onto CLOCK_MONOTONIC with an offset realtime - monotonic sampled at construction
//   and refreshed by service() (so a wall-clock step is absorbed within one service period).
//   A frame without a stamp gets the monotonic time at which it was read; stamps returned by
//   one bus never go backwards (clamped to the previous one).
// - receive() drains with recvmmsg(MSG_DONTWAIT) into mmsghdr/iovec/cmsg buffers sized at
//   construction; kernel-side drops are read from SO_RXQ_OVFL into rx_overflow (the kernel
//   reports them with the next frame that gets through).
// - send() uses MSG_DONTWAIT; ENOBUFS/EAGAIN count tx_dropped and drop (never retried).
// - service(now) polls the link (SIOCGIFFLAGS) every link_poll_interval_ns; down (or ENETDOWN /
//   ENODEV seen on send/receive) -> state Down and the socket is closed; up again -> reopened
//   (stats.reopens).
// RT: send/receive/service never allocate and never block. Construction throws:
// std::system_error when AF_CAN is missing or the interface does not exist,
// std::invalid_argument for a bad configuration.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "spray/can/can_bus.hpp"
#include "spray/can/can_filter.hpp"
#include "spray/can/can_frame.hpp"

namespace spray::can {

struct SocketCanConfig {
  std::string interface = "can0";
  std::vector<CanFilter> filters;       // empty: receive all ids; at most 512
  bool error_frames = true;             // CAN_RAW_ERR_FILTER = all classes
  bool receive_own_messages = false;    // CAN_RAW_RECV_OWN_MSGS
  bool loopback = true;                 // CAN_RAW_LOOPBACK: other local sockets see our frames
  // SO_RCVBUFFORCE, fallback SO_RCVBUF; 0 keeps the default. The default (~208 KiB) dropped own
  // echoes at 1 kHz (platform.md); 1 MiB (the kernel doubles it) holds > 1 s of 1 kHz traffic.
  int rcvbuf_bytes = 1 << 20;
  std::size_t batch_frames = 64;        // recvmmsg batch (1..1024)
  int64_t link_poll_interval_ns = 100'000'000;
};

// Throws std::invalid_argument naming the parameter ("socketcan.interface", ...).
void validate(const SocketCanConfig& config);

// The raw (SocketCAN) forms, exposed for tests: struct can_filter fields and can_id with flags.
struct RawCanFilter {
  uint32_t can_id;
  uint32_t can_mask;
};
RawCanFilter to_raw_filter(const CanFilter& filter);
uint32_t to_raw_can_id(const CanFrame& frame);
// Decodes can_id + len + data of a struct can_frame (error, RTR, EFF flags).
CanFrame from_raw_frame(uint32_t can_id, uint8_t len, std::span<const uint8_t, 8> data);
// realtime stamp -> monotonic axis with offset_ns = CLOCK_REALTIME - CLOCK_MONOTONIC.
constexpr int64_t realtime_to_monotonic_ns(int64_t realtime_ns, int64_t offset_ns) {
  return realtime_ns - offset_ns;
}

class SocketCanBus final : public CanBus {
 public:
  explicit SocketCanBus(SocketCanConfig config);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  SendResult send(const CanFrame& frame) override;
  std::size_t receive(std::span<CanFrame> out) override;
  BusState state() const override;
  const CanBusStats& stats() const override { return stats_; }
  void service(int64_t now_ns) override;

  // For poll()/epoll by the caller; -1 while Down.
  int fd() const { return fd_; }
  const SocketCanConfig& config() const { return config_; }
  // Receive buffer the kernel actually granted (it doubles the request; capped by
  // rmem_max unless SO_RCVBUFFORCE succeeded as root).
  int effective_rcvbuf_bytes() const { return effective_rcvbuf_; }
  bool rcvbuf_forced() const { return rcvbuf_forced_; }
  int64_t realtime_offset_ns() const { return realtime_offset_ns_; }

 private:
  struct Buffers;  // mmsghdr/iovec/can_frame/cmsg arrays, sized once
  bool open_socket(bool throw_on_error);
  void close_socket();
  void go_down();
  bool link_is_up() const;
  void refresh_clock_offset();

  SocketCanConfig config_;
  std::unique_ptr<Buffers> buf_;
  int fd_ = -1;
  int ioctl_fd_ = -1;   // unbound socket kept for SIOCGIFFLAGS while fd_ is closed
  CanBusStats stats_{};
  BusState controller_state_ = BusState::Active;
  bool down_ = false;
  int effective_rcvbuf_ = 0;
  bool rcvbuf_forced_ = false;
  uint32_t last_rxq_ovfl_ = 0;
  int64_t realtime_offset_ns_ = 0;
  int64_t next_poll_ns_ = 0;
  int64_t last_stamp_ns_ = 0;
};

}  // namespace spray::can
