// ReplayBus: frames come out when the clock reaches them; the daemon's own recorded frames are
// kept aside; what the loop sends is captured with the replay time.
#include "spray/daemon/cosimulation.hpp"

#include <gtest/gtest.h>

namespace spray::daemon {
namespace {

can::CandumpEntry at(uint32_t id, int64_t t_ns) {
  can::CandumpEntry e{};
  e.frame.id = id;
  e.frame.dlc = 1;
  e.frame.timestamp_ns = t_ns;
  e.interface = "vcan0";
  return e;
}

TEST(ReplayBus, DeliversFramesOnceTheClockReachesThem) {
  can::MessageRef own{};
  own.id = 0x220;
  own.dlc = 4;
  ReplayBus bus({at(0x190, 2'000'000), at(0x190, 1'000'000), at(0x220, 1'000'000)}, {own}, 16);
  EXPECT_EQ(bus.first_timestamp_ns(), 1'000'000);
  EXPECT_EQ(bus.last_timestamp_ns(), 2'000'000);
  std::array<can::CanFrame, 4> out{};
  bus.set_time_ns(500'000);
  EXPECT_EQ(bus.receive(out), 0u);
  bus.set_time_ns(1'000'000);
  ASSERT_EQ(bus.receive(out), 1u);  // the 0x220 of the recording is the daemon's own: kept aside
  EXPECT_EQ(out[0].id, 0x190u);
  EXPECT_EQ(bus.recorded_commands().size(), 1u);
  bus.set_time_ns(3'000'000);
  EXPECT_EQ(bus.receive(out), 1u);
  EXPECT_TRUE(bus.exhausted());
}

TEST(ReplayBus, CapturesWhatIsSentWithTheReplayTimeAndDropsPastCapacity) {
  ReplayBus bus({at(0x190, 0)}, {}, 2);
  bus.set_time_ns(7'000'000);
  can::CanFrame f{};
  f.id = 0x220;
  EXPECT_EQ(bus.send(f), can::SendResult::Ok);
  EXPECT_EQ(bus.send(f), can::SendResult::Ok);
  EXPECT_EQ(bus.send(f), can::SendResult::Dropped);
  ASSERT_EQ(bus.sent().size(), 2u);
  EXPECT_EQ(bus.sent()[0].timestamp_ns, 7'000'000);
  EXPECT_EQ(bus.send_overflow(), 1u);
}

}  // namespace
}  // namespace spray::daemon
