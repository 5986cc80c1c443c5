#include "spray/can/virtual_can_bus.hpp"

#include <gtest/gtest.h>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

using namespace spray::can;

namespace {
CanFrame frame(uint32_t id, uint8_t b0 = 0, bool ext = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.dlc = 1;
  f.data[0] = b0;
  return f;
}
}  // namespace

TEST(VirtualCanBus, FrameGoesToEveryOtherEndpointWithHubTime) {
  VirtualCanBus hub;
  auto& daemon = hub.endpoint("daemon");
  auto& rig = hub.endpoint("rig");
  auto& logger = hub.endpoint("logger");
  hub.set_time_ns(5'000'000);
  ASSERT_EQ(daemon.send(frame(0x181, 7)), SendResult::Ok);

  std::array<CanFrame, 4> out{};
  ASSERT_EQ(rig.receive(out), 1U);
  EXPECT_EQ(out[0].id, 0x181U);
  EXPECT_EQ(out[0].data[0], 7);
  EXPECT_EQ(out[0].timestamp_ns, 5'000'000);
  EXPECT_EQ(logger.receive(out), 1U);
  EXPECT_EQ(daemon.receive(out), 0U);  // own messages off by default
  EXPECT_EQ(daemon.stats().tx_frames, 1U);
  EXPECT_EQ(rig.stats().rx_frames, 1U);
}

TEST(VirtualCanBus, ReceiveOwnMessagesWhenConfigured) {
  VirtualCanBus hub;
  VirtualEndpointConfig cfg;
  cfg.receive_own_messages = true;
  auto& a = hub.endpoint("a", cfg);
  std::array<CanFrame, 2> out{};
  a.send(frame(1));
  EXPECT_EQ(a.receive(out), 1U);
}

TEST(VirtualCanBus, DeliveryIsFifoAndDeterministic) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  auto& c = hub.endpoint("c");
  a.send(frame(1));
  b.send(frame(2));
  a.send(frame(3));
  std::array<CanFrame, 8> out{};
  ASSERT_EQ(c.receive(out), 3U);
  EXPECT_EQ(out[0].id, 1U);
  EXPECT_EQ(out[1].id, 2U);
  EXPECT_EQ(out[2].id, 3U);
}

TEST(VirtualCanBus, ReceiveRespectsOutSizeAndKeepsTheRest) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  for (uint32_t i = 0; i < 5; ++i) a.send(frame(i));
  std::array<CanFrame, 2> out{};
  EXPECT_EQ(b.receive(out), 2U);
  EXPECT_EQ(b.pending(), 3U);
  EXPECT_EQ(b.receive(out), 2U);
  EXPECT_EQ(out[0].id, 2U);
}

TEST(VirtualCanBus, FullQueueCountsOverflowAndDropsNewest) {
  VirtualCanBus hub(4);
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  for (uint32_t i = 0; i < 6; ++i) EXPECT_EQ(a.send(frame(i)), SendResult::Ok);
  EXPECT_EQ(b.stats().rx_overflow, 2U);
  std::array<CanFrame, 8> out{};
  ASSERT_EQ(b.receive(out), 4U);
  EXPECT_EQ(out[3].id, 3U);
}

TEST(VirtualCanBus, EndpointFiltersLikeKernelFilters) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  VirtualEndpointConfig cfg;
  cfg.filters = {CanFilter::exact_std(0x181)};
  auto& b = hub.endpoint("b", cfg);
  a.send(frame(0x181));
  a.send(frame(0x182));
  a.send(frame(0x181, 0, true));
  std::array<CanFrame, 8> out{};
  ASSERT_EQ(b.receive(out), 1U);
  EXPECT_EQ(out[0].id, 0x181U);
  EXPECT_FALSE(out[0].extended);
}

TEST(VirtualCanBus, TapSeesEveryWireFrameWithSender) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("daemon");
  std::vector<std::string> seen;
  hub.set_tap([&](const CanFrame& f, std::string_view sender) {
    seen.push_back(std::string(sender) + ":" + std::to_string(f.id));
  });
  a.send(frame(9));
  ASSERT_EQ(seen.size(), 1U);
  EXPECT_EQ(seen[0], "daemon:9");
}

TEST(VirtualCanBus, DropIdFaultLosesOnlyThatId) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  hub.drop_id(0x181, false);
  EXPECT_EQ(a.send(frame(0x181)), SendResult::Ok);  // the sender cannot tell
  a.send(frame(0x182));
  std::array<CanFrame, 8> out{};
  ASSERT_EQ(b.receive(out), 1U);
  EXPECT_EQ(out[0].id, 0x182U);
  EXPECT_EQ(hub.frames_dropped_by_fault(), 1U);
  hub.drop_id(0x181, false, false);
  a.send(frame(0x181));
  EXPECT_EQ(b.receive(out), 1U);
}

TEST(VirtualCanBus, SetStateDeliversErrorFrameAndBusOffStopsTx) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  hub.set_state(BusState::ErrorPassive);
  EXPECT_EQ(a.state(), BusState::ErrorPassive);
  std::array<CanFrame, 8> out{};
  ASSERT_EQ(b.receive(out), 1U);
  EXPECT_TRUE(out[0].error);
  EXPECT_EQ(b.stats().error_passive, 1U);
  EXPECT_EQ(b.stats().rx_frames, 0U);

  hub.set_state(BusState::BusOff);
  EXPECT_EQ(a.send(frame(1)), SendResult::Down);
  EXPECT_EQ(a.stats().tx_dropped, 1U);
  a.receive(out);
  EXPECT_EQ(a.stats().bus_off, 1U);
  hub.set_state(BusState::Active);
  EXPECT_EQ(a.send(frame(1)), SendResult::Ok);
}

TEST(VirtualCanBus, LinkDownThenUpCountsReopenAfterService) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  a.send(frame(1));
  hub.set_link_down(true);
  EXPECT_EQ(b.state(), BusState::Down);
  EXPECT_EQ(a.send(frame(2)), SendResult::Down);
  std::array<CanFrame, 8> out{};
  EXPECT_EQ(b.receive(out), 0U);  // queued frame went with the "socket"
  hub.set_link_down(false);
  EXPECT_EQ(b.state(), BusState::Down);  // until service() reopens, as SocketCanBus
  a.service(0);
  b.service(0);
  EXPECT_EQ(b.state(), BusState::Active);
  EXPECT_EQ(b.stats().reopens, 1U);
  EXPECT_EQ(a.send(frame(3)), SendResult::Ok);
  ASSERT_EQ(b.receive(out), 1U);
  EXPECT_EQ(out[0].id, 3U);
}

TEST(VirtualCanBus, ConfigErrorsAreClear) {
  VirtualCanBus hub;
  hub.endpoint("a");
  EXPECT_THROW(hub.endpoint("a"), std::invalid_argument);
  EXPECT_THROW(hub.endpoint(""), std::invalid_argument);
  VirtualEndpointConfig cfg;
  cfg.filters = {CanFilter{0x800, 0x7FF, false}};
  EXPECT_THROW(hub.endpoint("b", cfg), std::invalid_argument);
  EXPECT_THROW(VirtualCanBus(0), std::invalid_argument);
}

TEST(VirtualCanBus, OversizedDlcIsDroppedNotDelivered) {
  VirtualCanBus hub;
  auto& a = hub.endpoint("a");
  auto& b = hub.endpoint("b");
  CanFrame f = frame(1);
  f.dlc = 9;
  EXPECT_EQ(a.send(f), SendResult::Dropped);
  EXPECT_EQ(b.pending(), 0U);
}
