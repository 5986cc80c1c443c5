// Host-side tests of SocketCanBus: configuration, the pure conversions, and the clear error on
// a kernel without AF_CAN. Socket behaviour on a real vcan0 is in drivers/vcan_test (run in the
// qemu VM by tests/vcan).
#include "spray/can/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

using namespace spray::can;

namespace {
bool host_has_af_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}
std::string invalid_argument_of(const SocketCanConfig& c) {
  try {
    validate(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SocketCanBus, ConstructionFailsClearlyWithoutAfCanOrInterface) {
  SocketCanConfig c;
  c.interface = "spraynone0";
  try {
    SocketCanBus bus(c);
    FAIL() << "constructed a bus on a nonexistent interface";
  } catch (const std::system_error& e) {
    const std::string msg = e.what();
    if (host_has_af_can()) {
      EXPECT_EQ(e.code().value(), ENODEV) << msg;
      EXPECT_NE(msg.find("spraynone0"), std::string::npos) << msg;
    } else {
      EXPECT_EQ(e.code().value(), EAFNOSUPPORT) << msg;
      EXPECT_NE(msg.find("AF_CAN not supported by this kernel"), std::string::npos) << msg;
      EXPECT_NE(msg.find("tools/vcan_vm"), std::string::npos) << msg;
    }
  }
}

TEST(SocketCanBus, ValidateNamesTheBadParameter) {
  SocketCanConfig c;
  EXPECT_EQ(invalid_argument_of(c), "");
  c.interface = "";
  EXPECT_NE(invalid_argument_of(c).find("socketcan.interface"), std::string::npos);
  c.interface = "a-name-longer-than-15";
  EXPECT_NE(invalid_argument_of(c).find("socketcan.interface"), std::string::npos);
  c = {};
  c.batch_frames = 0;
  EXPECT_NE(invalid_argument_of(c).find("socketcan.batch_frames"), std::string::npos);
  c = {};
  c.filters = {CanFilter::exact_std(0x123), CanFilter{0x800, 0x7FF, false}};
  EXPECT_NE(invalid_argument_of(c).find("socketcan.filters[1]"), std::string::npos);
  c = {};
  c.filters.assign(513, CanFilter::exact_std(1));
  EXPECT_NE(invalid_argument_of(c).find("at most 512"), std::string::npos);
  c = {};
  c.rcvbuf_bytes = -1;
  EXPECT_NE(invalid_argument_of(c).find("socketcan.rcvbuf_bytes"), std::string::npos);
  c = {};
  c.link_poll_interval_ns = 0;
  EXPECT_NE(invalid_argument_of(c).find("socketcan.link_poll_interval_ns"), std::string::npos);
}

TEST(SocketCanBus, RawFiltersCarryTheFrameFormat) {
  const RawCanFilter s = to_raw_filter(CanFilter::exact_std(0x181));
  EXPECT_EQ(s.can_id, 0x181U);
  EXPECT_EQ(s.can_mask, CAN_SFF_MASK | CAN_EFF_FLAG);
  const RawCanFilter e = to_raw_filter(CanFilter::exact_ext(0x0CFE48F0));
  EXPECT_EQ(e.can_id, 0x0CFE48F0U | CAN_EFF_FLAG);
  EXPECT_EQ(e.can_mask, CAN_EFF_MASK | CAN_EFF_FLAG);
}

TEST(SocketCanBus, RawIdRoundTrip) {
  CanFrame f;
  f.id = 0x0CFE48F0;
  f.extended = true;
  EXPECT_EQ(to_raw_can_id(f), 0x0CFE48F0U | CAN_EFF_FLAG);
  f.remote = true;
  EXPECT_EQ(to_raw_can_id(f), 0x0CFE48F0U | CAN_EFF_FLAG | CAN_RTR_FLAG);
  CanFrame e;
  e.error = true;
  e.id = 0x40;
  EXPECT_EQ(to_raw_can_id(e), 0x40U | CAN_ERR_FLAG);

  const std::array<uint8_t, 8> data{1, 2, 3, 4, 5, 6, 7, 8};
  CanFrame d = from_raw_frame(0x123, 3, data);
  EXPECT_EQ(d.id, 0x123U);
  EXPECT_FALSE(d.extended);
  EXPECT_EQ(d.dlc, 3);
  EXPECT_EQ(d.data[2], 3);
  EXPECT_EQ(d.data[3], 0);  // only dlc bytes copied
  d = from_raw_frame(0x18FF0080U | CAN_EFF_FLAG | CAN_RTR_FLAG, 2, data);
  EXPECT_TRUE(d.extended);
  EXPECT_TRUE(d.remote);
  EXPECT_EQ(d.id, 0x18FF0080U);
  EXPECT_EQ(d.data[0], 0);
  d = from_raw_frame(0x44U | CAN_ERR_FLAG, 8, data);
  EXPECT_TRUE(d.error);
  EXPECT_EQ(d.id, 0x44U);
  d = from_raw_frame(0x1, 15, data);  // a bogus length is clamped, never overruns
  EXPECT_EQ(d.dlc, 8);
}

TEST(SocketCanBus, RealtimeStampMovesOntoMonotonicAxis) {
  // realtime = monotonic + offset
  EXPECT_EQ(realtime_to_monotonic_ns(1'700'000'000'500'000'000LL, 1'700'000'000'000'000'000LL),
            500'000'000LL);
}
