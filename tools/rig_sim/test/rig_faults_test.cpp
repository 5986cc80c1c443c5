// spray-rig-sim --fault: parsing, the frames FaultBus rewrites, and the schedule's switches and
// marker frames, on an in-process bus (the SocketCAN run is tests/hil/hil_faults.sh).
#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <string>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/rig_sim/rig_faults.hpp"

namespace spray::rigsim {
namespace {

std::string repo(const char* rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/" + rel;
}

TEST(RigFaultParse, KindTimeAndDuration) {
  const RigFaultSpec a = parse_rig_fault("pressure_nan@5:0.3");
  EXPECT_EQ(a.kind, RigFaultKind::PressureNan);
  EXPECT_DOUBLE_EQ(a.at_s, 5.0);
  EXPECT_DOUBLE_EQ(a.for_s, 0.3);
  const RigFaultSpec b = parse_rig_fault("valve_stuck@12.5");
  EXPECT_EQ(b.kind, RigFaultKind::ValveStuck);
  EXPECT_LT(b.for_s, 0);
  for (int i = 0; i < static_cast<int>(RigFaultKind::Count); ++i) {
    const auto k = static_cast<RigFaultKind>(i);
    EXPECT_EQ(parse_rig_fault(std::string(to_string(k)) + "@1").kind, k);
  }
}

TEST(RigFaultParse, ErrorsSayWhat) {
  try {
    parse_rig_fault("pressure_blue@1");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown fault 'pressure_blue'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("valve_stuck"), std::string::npos);
  }
  EXPECT_THROW(parse_rig_fault("pressure_nan"), std::invalid_argument);
  EXPECT_THROW(parse_rig_fault("pressure_nan@x"), std::invalid_argument);
  EXPECT_THROW(parse_rig_fault("pressure_nan@1:-2"), std::invalid_argument);
  EXPECT_THROW(parse_rig_fault("pressure_nan@1:2s"), std::invalid_argument);
}

class FaultBusTest : public ::testing::Test {
 protected:
  can::DbcDatabase db = can::load_dbc_file(repo("config/rig-a.dbc"));
  can::VirtualCanBus hub{1024};
  can::VirtualCanEndpoint& rig_end = hub.endpoint("rig");
  can::VirtualCanEndpoint& daemon_end = hub.endpoint("daemon");
  FaultBus fb{rig_end, db};

  can::CanFrame one_received() {
    std::array<can::CanFrame, 8> rx{};
    const std::size_t n = daemon_end.receive(rx);
    EXPECT_EQ(n, 1u);
    return rx[0];
  }
};

TEST_F(FaultBusTest, RewritesPressureAndSpeedFramesOnlyWhenOn) {
  can::CanFrame p{};
  p.id = 0x190;
  p.dlc = 4;
  const float three = 3.0f;
  std::memcpy(p.data.data(), &three, 4);
  ASSERT_EQ(fb.send(p), can::SendResult::Ok);
  EXPECT_EQ(one_received().data, p.data);

  fb.pressure_range = true;
  fb.send(p);
  can::CanFrame r = one_received();
  float v = 0;
  std::memcpy(&v, r.data.data(), 4);
  EXPECT_FLOAT_EQ(v, 55.0f);  // DBC max 40 + 15
  fb.pressure_range = false;
  fb.pressure_dlc = true;
  fb.send(p);
  EXPECT_EQ(one_received().dlc, 2);
  fb.pressure_dlc = false;

  can::CanFrame s{};
  s.id = 0x0CFE48F0;  // WheelBasedSpeedDist from the tractor
  s.extended = true;
  s.dlc = 8;
  s.data = {0xD0, 0x07, 0, 0, 0, 0, 0xFF, 0x01};
  fb.speed_error = true;
  fb.send(s);
  r = one_received();
  EXPECT_EQ(r.data[0], 0x00);
  EXPECT_EQ(r.data[1], 0xFE);
  EXPECT_EQ(r.data[7], 0x01);
}

TEST_F(FaultBusTest, ScheduleSwitchesFaultsAndSendsMarkers) {
  RigFaultSchedule sched({parse_rig_fault("pressure_silent@1:0.5"), parse_rig_fault("valve_stuck@2")});
  sim::SimulatedRigFaults nf{};
  auto markers = [&] {
    std::array<can::CanFrame, 8> rx{};
    const std::size_t n = daemon_end.receive(rx);
    std::vector<std::pair<int, int>> m;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(rx[i].id, kMarkerId);
      m.emplace_back(rx[i].data[0], rx[i].data[1]);
    }
    return m;
  };
  sched.apply(0.5, nf, fb, rig_end);
  EXPECT_FALSE(nf.pressure_silent);
  EXPECT_TRUE(markers().empty());
  sched.apply(1.0, nf, fb, rig_end);
  EXPECT_TRUE(nf.pressure_silent);
  EXPECT_EQ(markers(), (std::vector<std::pair<int, int>>{{1, 1}}));
  sched.apply(1.2, nf, fb, rig_end);
  EXPECT_TRUE(markers().empty());
  sched.apply(1.5, nf, fb, rig_end);
  EXPECT_FALSE(nf.pressure_silent);
  EXPECT_EQ(markers(), (std::vector<std::pair<int, int>>{{1, 0}}));
  sched.apply(100.0, nf, fb, rig_end);
  EXPECT_TRUE(nf.valve_stuck);  // the node's fault: it takes and reports commands, the valve stays
  EXPECT_EQ(markers(), (std::vector<std::pair<int, int>>{{static_cast<int>(RigFaultKind::ValveStuck) + 1, 1}}));
  EXPECT_EQ(sched.transitions(), 3u);
}

}  // namespace
}  // namespace spray::rigsim
