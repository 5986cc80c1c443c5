// SocketCanBus on a real vcan interface (default vcan0, env SPRAY_VCAN_IF). Needs AF_CAN and
// root (ip link set down/up); on a host without CAN, tests/vcan runs this binary in the qemu VM
// of tools/vcan_vm. Waits are bounded by poll() timeouts; nothing asserts wall-clock timing.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/can/candump_log.hpp"
#include "spray/can/socketcan_bus.hpp"

using namespace spray::can;

namespace {
using spray::alloc::HeapAllocationCounter;

// Counts the calling thread's heap allocations while alive (RT contract checks).
struct CountAllocations {
  CountAllocations() : start(HeapAllocationCounter::this_thread_allocations()) {
    HeapAllocationCounter::track_this_thread();
  }
  ~CountAllocations() { HeapAllocationCounter::untrack_this_thread(); }
  static void pause() { HeapAllocationCounter::untrack_this_thread(); }
  static void resume() { HeapAllocationCounter::track_this_thread(); }
  int count() const { return static_cast<int>(HeapAllocationCounter::this_thread_allocations() - start); }
  uint64_t start;
};

std::string vcan_if() {
  const char* e = std::getenv("SPRAY_VCAN_IF");
  return e != nullptr ? e : "vcan0";
}

int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

SocketCanConfig config(std::vector<CanFilter> filters = {}) {
  SocketCanConfig c;
  c.interface = vcan_if();
  c.filters = std::move(filters);
  return c;
}

CanFrame frame(uint32_t id, std::initializer_list<uint8_t> bytes, bool ext = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.dlc = static_cast<uint8_t>(bytes.size());
  std::size_t i = 0;
  for (uint8_t b : bytes) f.data[i++] = b;
  return f;
}

// Receives until `want` frames arrived or `idle_ms` passed without any (poll on the fd).
std::vector<CanFrame> receive_n(SocketCanBus& bus, std::size_t want, int idle_ms = 2000) {
  std::vector<CanFrame> got;
  std::array<CanFrame, 64> buf{};
  while (got.size() < want) {
    const std::size_t n = bus.receive(buf);
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    if (n > 0) continue;
    if (bus.fd() < 0) break;
    pollfd p{bus.fd(), POLLIN, 0};
    if (::poll(&p, 1, idle_ms) <= 0) break;
  }
  return got;
}

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

// A bare CAN_RAW socket, to inject what SocketCanBus would not send (and to watch the wire).
struct RawSocket {
  int fd = -1;
  RawSocket() {
    fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, vcan_if().c_str(), IFNAMSIZ - 1);
    ::ioctl(fd, SIOCGIFINDEX, &ifr);
    sockaddr_can a{};
    a.can_family = AF_CAN;
    a.can_ifindex = ifr.ifr_ifindex;
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  ~RawSocket() { ::close(fd); }
  bool send(uint32_t can_id, std::initializer_list<uint8_t> bytes) {
    can_frame cf{};
    cf.can_id = can_id;
    cf.len = static_cast<uint8_t>(bytes.size());
    std::size_t i = 0;
    for (uint8_t b : bytes) cf.data[i++] = b;
    return ::write(fd, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf);
  }
};

class Vcan : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(sh("ip link set " + vcan_if() + " up"), 0); }
  void TearDown() override { sh("ip link set " + vcan_if() + " up"); }
};

}  // namespace

TEST_F(Vcan, SendAndReceiveStdExtRemote) {
  SocketCanBus a(config());
  SocketCanBus b(config());
  EXPECT_EQ(a.state(), BusState::Active);
  ASSERT_EQ(a.send(frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})), SendResult::Ok);
  ASSERT_EQ(a.send(frame(0x0CFE48F0, {1, 2, 3, 4, 5, 6, 7, 8}, true)), SendResult::Ok);
  CanFrame rtr = frame(0x701, {});
  rtr.remote = true;
  rtr.dlc = 1;
  ASSERT_EQ(a.send(rtr), SendResult::Ok);

  const auto got = receive_n(b, 3);
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[0].id, 0x123U);
  EXPECT_FALSE(got[0].extended);
  EXPECT_EQ(got[0].dlc, 4);
  EXPECT_EQ(got[0].data[3], 0xEF);
  EXPECT_EQ(got[1].id, 0x0CFE48F0U);
  EXPECT_TRUE(got[1].extended);
  EXPECT_EQ(got[1].data[7], 8);
  EXPECT_TRUE(got[2].remote);
  EXPECT_EQ(got[2].dlc, 1);
  EXPECT_EQ(a.stats().tx_frames, 3U);
  EXPECT_EQ(b.stats().rx_frames, 3U);
  EXPECT_TRUE(receive_n(a, 1, 100).empty()) << "own messages are off by default";
  std::printf("rcvbuf: requested %d, effective %d, forced %d\n", b.config().rcvbuf_bytes,
              b.effective_rcvbuf_bytes(), b.rcvbuf_forced() ? 1 : 0);
  EXPECT_GE(b.effective_rcvbuf_bytes(), b.config().rcvbuf_bytes);
}

TEST_F(Vcan, ReceiveOwnMessagesWhenConfigured) {
  auto c = config();
  c.receive_own_messages = true;
  SocketCanBus a(c);
  ASSERT_EQ(a.send(frame(0x321, {9})), SendResult::Ok);
  const auto got = receive_n(a, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].id, 0x321U);
}

TEST_F(Vcan, KernelFiltersDeliverOnlyConfiguredIds) {
  SocketCanBus tx(config());
  SocketCanBus rx(config({CanFilter::exact_std(0x181), CanFilter::exact_ext(0x0CFE48F0)}));
  tx.send(frame(0x182, {1}));
  tx.send(frame(0x181, {2}));
  tx.send(frame(0x181, {3}, true));         // same number, extended: not wanted
  tx.send(frame(0x0CFE48F0, {4}, true));
  tx.send(frame(0x0CFE48F1, {5}, true));
  tx.send(frame(0x7FF, {6}));                // end marker, filtered too
  const auto got = receive_n(rx, 10, 300);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x181U);
  EXPECT_FALSE(got[0].extended);
  EXPECT_EQ(got[0].data[0], 2);
  EXPECT_EQ(got[1].id, 0x0CFE48F0U);
  EXPECT_EQ(got[1].data[0], 4);
}

TEST_F(Vcan, TimestampsArePresentMonotonicAndOnTheMonotonicAxis) {
  SocketCanBus tx(config());
  SocketCanBus rx(config());
  const int64_t before = mono_ns();
  for (uint8_t i = 0; i < 50; ++i) tx.send(frame(0x100, {i}));
  const auto got = receive_n(rx, 50);
  const int64_t after = mono_ns();
  ASSERT_EQ(got.size(), 50U);
  int64_t prev = 0;
  for (const auto& f : got) {
    EXPECT_GT(f.timestamp_ns, 0);
    EXPECT_GE(f.timestamp_ns, prev);
    prev = f.timestamp_ns;
    // Kernel stamps are CLOCK_REALTIME; after the offset they must fall inside the send/read
    // window measured with CLOCK_MONOTONIC (slack: the offset's sampling error).
    EXPECT_GE(f.timestamp_ns, before - 5'000'000);
    EXPECT_LE(f.timestamp_ns, after + 5'000'000);
  }
  std::printf("first/last stamp - before: %lld / %lld us\n",
              static_cast<long long>((got.front().timestamp_ns - before) / 1000),
              static_cast<long long>((got.back().timestamp_ns - before) / 1000));
}

TEST_F(Vcan, BurstOf500DrainsWithoutLossWithTheEnlargedRcvbuf) {
  SocketCanBus tx(config());
  SocketCanBus rx(config());  // 1 MiB receive buffer
  int allocations = 0;
  {
    CountAllocations count;
    for (uint32_t i = 0; i < 500; ++i) {
      tx.send(frame(0x200, {static_cast<uint8_t>(i >> 8), static_cast<uint8_t>(i)}));
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0) << "send() allocated";
  EXPECT_EQ(tx.stats().tx_frames, 500U);
  // Drain in recvmmsg batches into a fixed buffer, counting allocations.
  std::vector<CanFrame> got;
  got.reserve(600);
  std::array<CanFrame, 128> batch{};
  {
    CountAllocations count;
    for (int idle = 0; got.size() < 500 && idle < 200;) {
      const std::size_t n = rx.receive(batch);
      if (n == 0) {
        CountAllocations::pause();
        pollfd p{rx.fd(), POLLIN, 0};
        idle += ::poll(&p, 1, 10) <= 0 ? 1 : 0;
        CountAllocations::resume();
      }
      for (std::size_t k = 0; k < n; ++k) got.push_back(batch[k]);  // reserved: no allocation
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0) << "receive() allocated";
  ASSERT_EQ(got.size(), 500U);
  for (uint32_t i = 0; i < 500; ++i) {
    ASSERT_EQ((got[i].data[0] << 8) | got[i].data[1], static_cast<int>(i)) << "order at " << i;
  }
  EXPECT_EQ(rx.stats().rx_overflow, 0U);
}

TEST_F(Vcan, SmallRcvbufOverflowsAndTheDropsAreCounted) {
  SocketCanBus tx(config());
  auto c = config();
  c.rcvbuf_bytes = 1;  // the kernel's minimum: a few frames
  SocketCanBus rx(c);
  for (uint32_t i = 0; i < 500; ++i) tx.send(frame(0x201, {static_cast<uint8_t>(i)}));
  auto got = receive_n(rx, 500, 300);
  // SO_RXQ_OVFL's count rides on the next frame that gets through: send one more.
  tx.send(frame(0x202, {0xFF}));
  const auto last = receive_n(rx, 1);
  got.insert(got.end(), last.begin(), last.end());
  std::printf("small rcvbuf (%d bytes): got %zu of 501, rx_overflow %llu\n", rx.effective_rcvbuf_bytes(),
              got.size(), static_cast<unsigned long long>(rx.stats().rx_overflow));
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().id, 0x202U);
  EXPECT_LT(got.size(), 501U);
  EXPECT_EQ(got.size() + rx.stats().rx_overflow, 501U);  // every loss is accounted for
}

// vcan has no qdisc (noqueue) and echoes synchronously, so a flood never returns ENOBUFS: all
// sends succeed and the losses show up at slow receivers instead. Tested as it really behaves.
TEST_F(Vcan, FloodOnVcanNeverFailsSendsReceiverCountsOverflow) {
  sh("ip link set dev " + vcan_if() + " qlen 1");  // busybox ip and iproute2 both take qlen
  SocketCanBus tx(config());
  auto c = config();
  c.rcvbuf_bytes = 1;
  SocketCanBus slow(c);
  constexpr int kN = 20000;
  int ok = 0;
  for (int i = 0; i < kN; ++i) ok += tx.send(frame(0x300, {static_cast<uint8_t>(i)})) == SendResult::Ok ? 1 : 0;
  sh("ip link set dev " + vcan_if() + " qlen 10");
  std::printf("flood %d: ok %d, tx_dropped %llu\n", kN, ok,
              static_cast<unsigned long long>(tx.stats().tx_dropped));
  EXPECT_EQ(static_cast<uint64_t>(ok), tx.stats().tx_frames);
  EXPECT_EQ(tx.stats().tx_frames + tx.stats().tx_dropped, static_cast<uint64_t>(kN));
  EXPECT_EQ(tx.stats().tx_dropped, 0U) << "vcan returned ENOBUFS: the comment above is wrong";
  (void)receive_n(slow, kN, 200);
  tx.send(frame(0x301, {0}));  // carries the SO_RXQ_OVFL count
  (void)receive_n(slow, 1);
  EXPECT_GT(slow.stats().rx_overflow, 0U);
}

TEST_F(Vcan, InjectedErrorFramesDriveStateAndCounters) {
  SocketCanBus rx(config());
  auto quiet = config();
  quiet.error_frames = false;
  SocketCanBus no_err(quiet);
  RawSocket raw;
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_BUSERROR, {0, 0, CAN_ERR_PROT_STUFF, 0, 0, 0, 0, 0}));
  auto got = receive_n(rx, 3);
  ASSERT_EQ(got.size(), 3U);
  EXPECT_TRUE(got[0].error);
  EXPECT_EQ(got[0].id, static_cast<uint32_t>(CAN_ERR_CRTL));
  EXPECT_EQ(rx.state(), BusState::ErrorPassive);
  EXPECT_EQ(rx.stats().error_passive, 1U);
  EXPECT_EQ(rx.stats().controller_errors, 2U);
  EXPECT_EQ(rx.stats().protocol_errors, 1U);

  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(receive_n(rx, 1).size(), 1U);
  EXPECT_EQ(rx.state(), BusState::BusOff);
  EXPECT_EQ(rx.stats().bus_off, 1U);
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(receive_n(rx, 1).size(), 1U);
  EXPECT_EQ(rx.state(), BusState::Active);
  EXPECT_EQ(rx.stats().error_frames, 5U);
  EXPECT_EQ(rx.stats().rx_frames, 0U);

  EXPECT_TRUE(receive_n(no_err, 1, 100).empty()) << "error frames off: none delivered";
  EXPECT_EQ(no_err.state(), BusState::Active);
}

TEST_F(Vcan, InterfaceDownThenUpIsDetectedAndReopened) {
  SocketCanBus bus(config());
  SocketCanBus peer(config());
  int64_t t = mono_ns();
  bus.service(t);
  ASSERT_EQ(bus.state(), BusState::Active);

  ASSERT_EQ(sh("ip link set " + vcan_if() + " down"), 0);
  EXPECT_EQ(bus.send(frame(0x400, {1})), SendResult::Down) << "ENETDOWN on send";
  EXPECT_EQ(bus.state(), BusState::Down);
  EXPECT_EQ(bus.fd(), -1);
  std::array<CanFrame, 4> buf{};
  EXPECT_EQ(bus.receive(buf), 0U);
  t += 200'000'000;
  bus.service(t);  // still down: no reopen
  peer.service(t);  // detects it by polling the link flags
  EXPECT_EQ(peer.state(), BusState::Down);
  EXPECT_EQ(bus.stats().reopens, 0U);

  ASSERT_EQ(sh("ip link set " + vcan_if() + " up"), 0);
  t += 200'000'000;
  {
    CountAllocations count;
    bus.service(t);  // reopens the socket
    peer.service(t);
    EXPECT_EQ(count.count(), 0) << "service()/reopen allocated";
  }
  EXPECT_EQ(bus.state(), BusState::Active);
  EXPECT_EQ(bus.stats().reopens, 1U);
  EXPECT_EQ(peer.stats().reopens, 1U);
  ASSERT_EQ(bus.send(frame(0x401, {2})), SendResult::Ok);
  const auto got = receive_n(peer, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].id, 0x401U);
}

TEST_F(Vcan, CansendFrameIsDecoded) {
  SocketCanBus rx(config());
  ASSERT_EQ(sh("cansend " + vcan_if() + " 123#DEADBEEF"), 0);
  ASSERT_EQ(sh("cansend " + vcan_if() + " 18FEF100#0102"), 0);
  const auto got = receive_n(rx, 2);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x123U);
  EXPECT_EQ(got[0].dlc, 4);
  EXPECT_EQ(got[0].data[0], 0xDE);
  EXPECT_EQ(got[1].id, 0x18FEF100U);
  EXPECT_TRUE(got[1].extended);
  EXPECT_EQ(got[1].data[1], 0x02);
}

TEST_F(Vcan, FramesSentAreCapturedByCandumpAndParsedByCandumpReader) {
  const std::string log = "/tmp/spray_candump_capture.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (std::freopen(log.c_str(), "w", stdout) == nullptr) _exit(127);
    ::execlp("candump", "candump", "-L", vcan_if().c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  SocketCanBus tx(config());
  // Probe until candump is listening (its file shows a line), bounded to ~5 s.
  bool ready = false;
  for (int i = 0; i < 250 && !ready; ++i) {
    tx.send(frame(0x7F0, {0}));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::ifstream f(log);
    std::string line;
    ready = static_cast<bool>(std::getline(f, line));
  }
  ASSERT_TRUE(ready) << "candump did not start";
  const std::vector<CanFrame> sent = {frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}),
                                      frame(0x0CFE48F0, {0xE8, 0x03, 0, 0, 0xFF, 0xFF, 0xFF, 0x01}, true),
                                      frame(0x5A1, {})};
  for (const auto& f : sent) ASSERT_EQ(tx.send(f), SendResult::Ok);
  tx.send(frame(0x7F1, {0}));  // end marker
  std::vector<CandumpEntry> entries;
  for (int i = 0; i < 250; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    entries = CandumpReader::read_all(log);
    if (!entries.empty() && entries.back().frame.id == 0x7F1U) break;
  }
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  std::vector<CandumpEntry> data;
  for (auto& e : entries) {
    if (e.frame.id != 0x7F0U && e.frame.id != 0x7F1U) data.push_back(e);
  }
  ASSERT_EQ(data.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(data[i].interface, vcan_if());
    EXPECT_EQ(data[i].frame.id, sent[i].id);
    EXPECT_EQ(data[i].frame.extended, sent[i].extended);
    EXPECT_EQ(data[i].frame.dlc, sent[i].dlc);
    EXPECT_EQ(data[i].frame.data, sent[i].data);
    EXPECT_GT(data[i].frame.timestamp_ns, 0);
  }
  std::remove(log.c_str());
}
