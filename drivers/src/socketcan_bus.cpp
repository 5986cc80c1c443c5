#include "spray/can/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>  // struct scm_timestamping
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>

#include "spray/can/can_error_frame.hpp"

namespace spray::can {

namespace {

constexpr std::size_t kMaxBatch = 1024;
// Room for SO_TIMESTAMPING (3 timespecs), SO_TIMESTAMPNS and SO_RXQ_OVFL control messages.
constexpr std::size_t kCmsgBytes = CMSG_SPACE(sizeof(scm_timestamping)) +
                                   CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t));
constexpr std::size_t kCmsgWords = (kCmsgBytes + sizeof(uint64_t) - 1) / sizeof(uint64_t);

int64_t to_ns(const timespec& ts) {
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000LL + static_cast<int64_t>(ts.tv_nsec);
}

int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);  // vDSO: no syscall, cannot block
  return to_ns(ts);
}

bool is_link_gone(int err) { return err == ENETDOWN || err == ENODEV || err == ENXIO; }

void fill_ifreq(ifreq& ifr, const std::string& name) {
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, name.data(), name.size());  // validated: < IFNAMSIZ
}

}  // namespace

struct SocketCanBus::Buffers {
  std::vector<mmsghdr> msgs;
  std::vector<iovec> iovs;
  std::vector<can_frame> frames;
  std::vector<uint64_t> cmsg;  // kCmsgWords per message; uint64_t for cmsghdr alignment
  std::vector<can_filter> filters;
};

// ---- pure helpers --------------------------------------------------------------------------

void validate(const SocketCanConfig& c) {
  if (c.interface.empty() || c.interface.size() >= IFNAMSIZ) {
    throw std::invalid_argument("socketcan.interface: '" + c.interface +
                                "' must be 1.." + std::to_string(IFNAMSIZ - 1) + " characters");
  }
  if (c.filters.size() > CAN_RAW_FILTER_MAX) {
    throw std::invalid_argument("socketcan.filters: " + std::to_string(c.filters.size()) +
                                " filters, the kernel accepts at most " +
                                std::to_string(CAN_RAW_FILTER_MAX));
  }
  for (std::size_t i = 0; i < c.filters.size(); ++i) {
    const std::string what = "socketcan.filters[" + std::to_string(i) + "]";
    validate_filter(c.filters[i], what.c_str());
  }
  if (c.rcvbuf_bytes < 0) {
    throw std::invalid_argument("socketcan.rcvbuf_bytes: must be >= 0 (0 keeps the default)");
  }
  if (c.batch_frames == 0 || c.batch_frames > kMaxBatch) {
    throw std::invalid_argument("socketcan.batch_frames: must be 1.." + std::to_string(kMaxBatch));
  }
  if (c.link_poll_interval_ns <= 0) {
    throw std::invalid_argument("socketcan.link_poll_interval_ns: must be > 0");
  }
}

RawCanFilter to_raw_filter(const CanFilter& f) {
  // CAN_EFF_FLAG in the mask makes the frame format part of the match; RTR frames pass too.
  if (f.extended) {
    return {(f.id & CAN_EFF_MASK) | CAN_EFF_FLAG, (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG};
  }
  return {f.id & CAN_SFF_MASK, (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG};
}

uint32_t to_raw_can_id(const CanFrame& f) {
  if (f.error) {
    return (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  }
  uint32_t id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.remote) {
    id |= CAN_RTR_FLAG;
  }
  return id;
}

CanFrame from_raw_frame(uint32_t can_id, uint8_t len, std::span<const uint8_t, 8> data) {
  CanFrame f;
  f.dlc = len > CAN_MAX_DLEN ? static_cast<uint8_t>(CAN_MAX_DLEN) : len;
  if ((can_id & CAN_ERR_FLAG) != 0U) {
    f.error = true;
    f.id = can_id & CAN_ERR_MASK;
  } else {
    f.extended = (can_id & CAN_EFF_FLAG) != 0U;
    f.remote = (can_id & CAN_RTR_FLAG) != 0U;
    f.id = can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  if (!f.remote) {
    std::memcpy(f.data.data(), data.data(), f.dlc);
  }
  return f;
}

// ---- SocketCanBus --------------------------------------------------------------------------

SocketCanBus::SocketCanBus(SocketCanConfig config)
    : config_(std::move(config)), buf_(std::make_unique<Buffers>()) {
  validate(config_);
  const std::size_t n = config_.batch_frames;
  buf_->msgs.resize(n);
  buf_->iovs.resize(n);
  buf_->frames.resize(n);
  buf_->cmsg.assign(n * kCmsgWords, 0);
  for (const auto& f : config_.filters) {
    const RawCanFilter r = to_raw_filter(f);
    buf_->filters.push_back(can_filter{r.can_id, r.can_mask});
  }

  ioctl_fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (ioctl_fd_ < 0) {
    const int err = errno;
    if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
      throw std::system_error(err, std::generic_category(),
                              "AF_CAN not supported by this kernel: socket(PF_CAN, SOCK_RAW, "
                              "CAN_RAW) failed (load can and can-raw; vcan tests run in the qemu "
                              "VM: see tools/vcan_vm)");
    }
    throw std::system_error(err, std::generic_category(), "SocketCanBus: socket(PF_CAN)");
  }
  refresh_clock_offset();
  try {
    open_socket(true);
  } catch (...) {
    ::close(ioctl_fd_);
    throw;
  }
  if (!link_is_up()) {
    go_down();  // bound but the link is down: service() reopens when it comes up
  }
}

SocketCanBus::~SocketCanBus() {
  close_socket();
  if (ioctl_fd_ >= 0) {
    ::close(ioctl_fd_);
  }
}

bool SocketCanBus::open_socket(bool throw_on_error) {
  auto fail = [&](const char* what) {
    const int err = errno;
    if (fd_ >= 0) {
      ::close(fd_);
      fd_ = -1;
    }
    if (throw_on_error) {
      throw std::system_error(err, std::generic_category(),
                              "SocketCanBus(" + config_.interface + "): " + what);
    }
    return false;
  };
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    return fail("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
  }
  ifreq ifr{};
  fill_ifreq(ifr, config_.interface);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    return fail(errno == ENODEV ? "interface not found (SIOCGIFINDEX: no such device)"
                                : "SIOCGIFINDEX");
  }
  const int ifindex = ifr.ifr_ifindex;

  if (!buf_->filters.empty() &&
      ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, buf_->filters.data(),
                   static_cast<socklen_t>(buf_->filters.size() * sizeof(can_filter))) < 0) {
    return fail("setsockopt(CAN_RAW_FILTER)");
  }
  const can_err_mask_t err_mask = config_.error_frames ? CAN_ERR_MASK : 0U;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    return fail("setsockopt(CAN_RAW_ERR_FILTER)");
  }
  const int loopback = config_.loopback ? 1 : 0;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof loopback) < 0) {
    return fail("setsockopt(CAN_RAW_LOOPBACK)");
  }
  const int own = config_.receive_own_messages ? 1 : 0;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) {
    return fail("setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  }
  if (config_.rcvbuf_bytes > 0) {
    // FORCE ignores rmem_max (needs CAP_NET_ADMIN); otherwise the kernel caps at rmem_max.
    rcvbuf_forced_ = ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &config_.rcvbuf_bytes,
                                  sizeof config_.rcvbuf_bytes) == 0;
    if (!rcvbuf_forced_) {
      (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &config_.rcvbuf_bytes,
                         sizeof config_.rcvbuf_bytes);
    }
  }
  socklen_t len = sizeof effective_rcvbuf_;
  (void)::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &effective_rcvbuf_, &len);

  const int ts_flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof ts_flags) < 0) {
    const int on = 1;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);  // fallback
  }
  const int ovfl = 1;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &ovfl, sizeof ovfl);
  last_rxq_ovfl_ = 0;  // the counter is per socket

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    return fail("bind");
  }
  return true;
}

void SocketCanBus::close_socket() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void SocketCanBus::go_down() {
  close_socket();
  down_ = true;
}

bool SocketCanBus::link_is_up() const {
  ifreq ifr{};
  fill_ifreq(ifr, config_.interface);
  if (::ioctl(ioctl_fd_, SIOCGIFFLAGS, &ifr) < 0) {
    return false;  // ENODEV: the interface is gone
  }
  // IFF_UP only: a bus-off controller drops IFF_RUNNING (carrier) but must stay readable.
  return (ifr.ifr_flags & IFF_UP) != 0;
}

void SocketCanBus::refresh_clock_offset() {
  // Bracket the realtime read with two monotonic reads; the midpoint halves the error.
  const int64_t m0 = clock_ns(CLOCK_MONOTONIC);
  const int64_t r = clock_ns(CLOCK_REALTIME);
  const int64_t m1 = clock_ns(CLOCK_MONOTONIC);
  realtime_offset_ns_ = r - (m0 + (m1 - m0) / 2);
}

BusState SocketCanBus::state() const { return down_ ? BusState::Down : controller_state_; }

SendResult SocketCanBus::send(const CanFrame& frame) {
  if (fd_ < 0) {
    ++stats_.tx_dropped;
    return SendResult::Down;
  }
  if (frame.dlc > CAN_MAX_DLEN) {
    ++stats_.tx_dropped;
    return SendResult::Dropped;
  }
  can_frame cf{};
  cf.can_id = to_raw_can_id(frame);
  cf.len = frame.dlc;
  if (!frame.remote) {
    std::memcpy(cf.data, frame.data.data(), frame.dlc);
  }
  const ssize_t r = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT);
  if (r == static_cast<ssize_t>(sizeof cf)) {
    ++stats_.tx_frames;
    return SendResult::Ok;
  }
  ++stats_.tx_dropped;  // ENOBUFS, EAGAIN, ...: dropped, never retried
  if (r < 0 && is_link_gone(errno)) {
    go_down();
    return SendResult::Down;
  }
  return SendResult::Dropped;
}

std::size_t SocketCanBus::receive(std::span<CanFrame> out) {
  std::size_t total = 0;
  Buffers& b = *buf_;
  while (fd_ >= 0 && total < out.size()) {
    const std::size_t want = std::min(out.size() - total, b.msgs.size());
    for (std::size_t i = 0; i < want; ++i) {
      b.iovs[i].iov_base = &b.frames[i];
      b.iovs[i].iov_len = sizeof(can_frame);
      msghdr& h = b.msgs[i].msg_hdr;
      h.msg_name = nullptr;
      h.msg_namelen = 0;
      h.msg_iov = &b.iovs[i];
      h.msg_iovlen = 1;
      h.msg_control = &b.cmsg[i * kCmsgWords];
      h.msg_controllen = kCmsgWords * sizeof(uint64_t);
      h.msg_flags = 0;
      b.msgs[i].msg_len = 0;
    }
    const int n = ::recvmmsg(fd_, b.msgs.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (n < 0) {
      if (is_link_gone(errno)) {
        go_down();
      }
      break;  // EAGAIN: drained; anything else: try again next cycle
    }
    const int64_t read_mono_ns = clock_ns(CLOCK_MONOTONIC);
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      if (b.msgs[i].msg_len != sizeof(can_frame)) {
        continue;  // not a classic frame (CAN FD is off, so should not happen)
      }
      const can_frame& cf = b.frames[i];
      CanFrame f = from_raw_frame(cf.can_id, cf.len, std::span<const uint8_t, 8>(cf.data, 8));
      f.timestamp_ns = read_mono_ns;
      msghdr& h = b.msgs[i].msg_hdr;
      for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
        if (c->cmsg_level != SOL_SOCKET) {
          continue;
        }
        if (c->cmsg_type == SO_TIMESTAMPING) {
          scm_timestamping ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          if (ts.ts[0].tv_sec != 0 || ts.ts[0].tv_nsec != 0) {
            f.timestamp_ns = realtime_to_monotonic_ns(to_ns(ts.ts[0]), realtime_offset_ns_);
          }
        } else if (c->cmsg_type == SO_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          f.timestamp_ns = realtime_to_monotonic_ns(to_ns(ts), realtime_offset_ns_);
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
          uint32_t dropped = 0;
          std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
          stats_.rx_overflow += dropped - last_rxq_ovfl_;  // cumulative, wraps as uint32
          last_rxq_ovfl_ = dropped;
        }
      }
      // Never backwards: until the kernel's timestamp static key is on (it is enabled from a
      // work queue after the first SO_TIMESTAMPING socket), frames arrive unstamped and get the
      // later read time; the first stamped ones after them would otherwise go back in time.
      if (f.timestamp_ns < last_stamp_ns_) {
        f.timestamp_ns = last_stamp_ns_;
      }
      last_stamp_ns_ = f.timestamp_ns;
      if (f.error) {
        controller_state_ = apply_error_frame(f, controller_state_, stats_);
      } else {
        ++stats_.rx_frames;
      }
      out[total++] = f;
    }
    if (static_cast<std::size_t>(n) < want) {
      break;
    }
  }
  return total;
}

void SocketCanBus::service(int64_t now_ns) {
  if (now_ns < next_poll_ns_) {
    return;
  }
  next_poll_ns_ = now_ns + config_.link_poll_interval_ns;
  refresh_clock_offset();
  const bool up = link_is_up();
  if (!down_ && !up) {
    go_down();
  } else if (down_ && up && open_socket(false)) {
    down_ = false;
    controller_state_ = BusState::Active;
    ++stats_.reopens;
  }
}

}  // namespace spray::can
