// spray-rig-sim's core on an in-process bus (the host has no AF_CAN; the SocketCAN run is
// tests/hil in the VM): filters, the RigStatus tap, and metrics against the held set point.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/rig_sim/rig_sim.hpp"
#include "spray/sim/scenario_toml.hpp"

namespace spray::rigsim {
namespace {

std::string repo(const char* rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/" + rel;
}

constexpr int64_t kMs = 1'000'000;

class RigSimCoreTest : public ::testing::Test {
 protected:
  can::DbcDatabase db = can::load_dbc_file(repo("config/rig-a.dbc"));
  can::VirtualCanBus hub{4096};
  can::VirtualCanEndpoint& daemon_end = hub.endpoint("daemon");
  can::VirtualCanEndpoint& rig_end =
      hub.endpoint("rig", can::VirtualEndpointConfig{daemon_filters(db, "SprayRigD")});
  can::RigStatusConfig status_cfg{};
  can::RigStatusCodec status{db, status_cfg};
  sim::SimConfig sim_cfg{};

  void send_status(double set_point_bar) {
    can::RigStatus s{};
    s.set_point_bar = set_point_bar;
    can::CanFrame f{};
    ASSERT_NE(status.encode(s, f), can::CodecStatus::ShortFrame);
    ASSERT_EQ(daemon_end.send(f), can::SendResult::Ok);
  }
};

TEST_F(RigSimCoreTest, FiltersAreExactlyTheDaemonsMessages) {
  const auto f = daemon_filters(db, "SprayRigD");
  ASSERT_EQ(f.size(), 3U);  // ValveCommand, SectionCommand, RigStatus
  EXPECT_EQ(f[0].id, 0x220U);
  EXPECT_EQ(f[1].id, 0x230U);
  EXPECT_TRUE(f[2].extended);
  EXPECT_EQ(f[2].id, 0x18FF2080U);
  EXPECT_EQ(f[2].mask, can::kExtIdMask);  // one source address: not ext_ignoring_source
  EXPECT_THROW(daemon_filters(db, "NoSuchNode"), std::invalid_argument);
}

TEST_F(RigSimCoreTest, TapHoldsTheLastSetPointAndPassesEveryFrameOn) {
  StatusTap tap(rig_end, db, status_cfg);
  EXPECT_TRUE(std::isnan(tap.set_point_bar()));
  send_status(2.5);
  can::CanFrame wrong = status.message().make_frame();
  wrong.dlc = 3;  // a RigStatus with the wrong DLC: rejected, the held value stays
  daemon_end.send(wrong);
  std::array<can::CanFrame, 8> out{};
  EXPECT_EQ(tap.receive(out), 2U);
  EXPECT_DOUBLE_EQ(tap.set_point_bar(), 2.5);
  EXPECT_EQ(tap.status_frames(), 1U);
  EXPECT_EQ(tap.status_rejects(), 1U);
  send_status(std::nan(""));  // "not available": no set point in force
  EXPECT_EQ(tap.receive(out), 1U);
  EXPECT_TRUE(std::isnan(tap.set_point_bar()));
}

TEST_F(RigSimCoreTest, MetricsUseTheHeldSetPointFromTheDaemonsStatus) {
  RigSimCore core(sim_cfg, db, status_cfg, rig_end, nullptr, 1.0, 1e-3);
  const int64_t t0 = 5'000 * kMs;
  const double set_point = 3.0;
  for (int i = 0; i <= 1000; ++i) {
    if (i == 100) send_status(set_point);  // no daemon command: the valve does not move
    hub.set_time_ns(t0 + i * kMs);
    core.cycle(t0 + i * kMs);
  }
  const double p = core.world().plant().true_pressure_bar();
  const auto m = core.world().metrics().report();
  EXPECT_EQ(core.recorded(), 1001U);
  // Before the first status there is no set point: the error counts from 100 ms on only.
  EXPECT_NEAR(m.iae_bar_s, std::fabs(set_point - p) * 0.9, 0.02 * std::fabs(set_point - p));
  EXPECT_FALSE(m.dose_error_pct.has_value());  // no scenario: no target rate
}

TEST_F(RigSimCoreTest, MetricsStopAtTheScenarioEndWhileTheRigRunsOn) {
  const sim::Scenario s = sim::parse_scenario_toml(R"(
[scenario]
name = "one-second"
rig = "rig-a"
duration_s = 1.0
set_point = "rate"
[vehicle]
speed = [ { t_s = 0.0, mps = 2.0 } ]
[events]
target_rate = [ { t_s = 0.0, l_per_ha = 200.0 } ]
)", "inline");
  RigSimCore core(sim_cfg, db, status_cfg, rig_end, &s, 2.0, 1e-3);
  std::array<can::CanFrame, 64> rx{};
  std::size_t pressure_frames = 0;
  for (int i = 0; i < 1500; ++i) {
    hub.set_time_ns(i * kMs);
    core.cycle(i * kMs);
    for (std::size_t n = daemon_end.receive(rx), k = 0; k < n; ++k)
      pressure_frames += rx[k].id == 0x190U ? 1 : 0;
  }
  EXPECT_EQ(core.cycles(), 1500U);
  EXPECT_EQ(core.recorded(), 1001U);  // t = 0 .. 1.000 s
  EXPECT_EQ(pressure_frames, 1500U);  // the nodes keep sending after the scenario
}

}  // namespace
}  // namespace spray::rigsim
