// The simulated nodes seen from the daemon's side of the bus, through the daemon's decoders.
#include "spray/sim/simulated_rig_nodes.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/sim/rig_a_plant.hpp"

namespace spray::sim {
namespace {

std::string repo(const char* rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/" + rel;
}

class NodesTest : public ::testing::Test {
 protected:
  can::DbcDatabase db = can::load_dbc_file(repo("config/rig-a.dbc"));
  can::VirtualCanBus hub{4096};
  can::VirtualCanEndpoint& sim_end = hub.endpoint("sim");
  can::VirtualCanEndpoint& ctl_end = hub.endpoint("controller");
  SimulatedRigNodesConfig cfg{};
  RigAPlant plant{RigAParams{}, 7};
  SimulatedRigNodes nodes{db, cfg, plant, sim_end};
  can::PressureTransducer transducer{db, cfg.pressure};
  can::GroundSpeed speed{db, cfg.speed};
  can::ValveNode valve{db, cfg.valve};

  int64_t t = 0;
  // One simulated millisecond; returns what the controller's decoders made of the frames.
  can::DecodeResult tick(double wheel_mps = 2.0) {
    hub.set_time_ns(t);
    nodes.step(t, t == 0 ? 0.0 : 1e-3, wheel_mps);
    t += 1'000'000;
    can::DecodeResult pressure = can::DecodeResult::NotMine;
    std::array<can::CanFrame, 64> rx{};
    const std::size_t n = ctl_end.receive(rx);
    for (std::size_t i = 0; i < n; ++i) {
      const auto r = transducer.on_frame(rx[i]);
      if (transducer.pdo_message().matches(rx[i])) pressure = r;
      speed.on_frame(rx[i]);
    }
    return pressure;
  }
  void command(double volts) {
    can::CanFrame f{};
    valve.encode_command(volts, true, f);
    ctl_end.send(f);
  }
};

TEST_F(NodesTest, TransducerSendsEveryMillisecondAndSpeedEvery100) {
  int pressure_frames = 0;
  for (int i = 0; i < 300; ++i)
    if (tick() == can::DecodeResult::Accepted) ++pressure_frames;
  EXPECT_EQ(pressure_frames, 300);
  ASSERT_TRUE(speed.latest(t).has_value());
  EXPECT_NEAR(speed.latest(t)->speed_mps, 2.0, 1e-3);
}

TEST_F(NodesTest, ValveNodeStopsTheMotorAfterTheCommandTimeout) {
  tick();
  command(6.0);
  tick();
  EXPECT_TRUE(nodes.motor_enabled());
  EXPECT_DOUBLE_EQ(nodes.motor_voltage_v(), 6.0);
  for (int i = 0; i < 49; ++i) tick();
  EXPECT_TRUE(nodes.motor_enabled()) << "still within 50 ms of the command";
  for (int i = 0; i < 3; ++i) tick();
  EXPECT_FALSE(nodes.motor_enabled());
  EXPECT_EQ(nodes.motor_voltage_v(), 0.0);
  EXPECT_EQ(nodes.stats().command_timeouts, 1u);
}

TEST_F(NodesTest, AStuckValveTakesAndReportsTheCommandButDoesNotMove) {
  tick();
  nodes.faults().valve_stuck = true;
  const double x0 = plant.valve_angle_deg();
  for (int i = 0; i < 500; ++i) {
    command(12.0);
    tick();
  }
  EXPECT_TRUE(nodes.motor_enabled());
  EXPECT_DOUBLE_EQ(nodes.motor_voltage_v(), 12.0);  // what its ValveStatus reports
  EXPECT_EQ(plant.valve_angle_deg(), x0);
  nodes.faults().valve_stuck = false;
  command(12.0);
  tick();
  EXPECT_GT(plant.valve_angle_deg(), x0);
}

TEST_F(NodesTest, FaultsShowUpAsTheDecoderRejectsThem) {
  tick();
  nodes.faults().pressure_nan = true;
  EXPECT_EQ(tick(), can::DecodeResult::NotFinite);
  nodes.faults().pressure_nan = false;
  nodes.faults().pressure_silent = true;
  EXPECT_EQ(tick(), can::DecodeResult::NotMine);  // nothing sent
  nodes.faults().pressure_silent = false;
  EXPECT_EQ(tick(), can::DecodeResult::Accepted);
  nodes.faults().speed_source_address = 0x26;
  for (int i = 0; i < 200; ++i) tick();
  EXPECT_GE(speed.counters().get(can::DecodeResult::WrongSource), 1u);
}

}  // namespace
}  // namespace spray::sim
