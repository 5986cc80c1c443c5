#include "spray/daemon/supervisor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <vector>

namespace spray::daemon {
namespace {

using spray::can::BusState;

constexpr int64_t ms(int64_t v) { return v * kNsPerMs; }

// A simulated rig around the supervisor at 1 kHz: sources send frames at their periods, the
// supervisor is stepped once per millisecond, the section feedback follows the command unless
// a section is stuck.
class Bench {
 public:
  explicit Bench(const SupervisorConfig& cfg = {}) : sup(cfg) {}

  // Sources.
  bool pressure_on = true, pressure_ok = true;
  double p_bar = 3.0;
  bool speed_on = true, speed_ok = true;
  double speed_mps = 2.0;
  int64_t speed_period_ns = ms(100);
  bool heartbeat_on = true;
  uint32_t requested_sections = 0x3F, stuck_closed = 0, stuck_open = 0;
  BusState bus = BusState::Active;
  uint32_t overrun_streak = 0;
  double target_lpha = 200, applied_lpha = 200;
  bool spray = true;
  bool valve_judged = true, valve_stuck = false;  // the valve response monitor's verdict
  bool ground_dropout = false, sources_disagree = false;  // the speed fusion's warnings

  Supervisor sup;
  int64_t t = 0;  // time of the next step
  std::optional<int64_t> last_p, last_speed, last_hb;
  bool p_frame_valid = false, speed_frame_valid = false;
  double p_frame = 0, speed_frame = 0;

  const SupervisorDecision& step() {
    if (pressure_on && (!last_p || t - *last_p >= ms(1))) {
      last_p = t;
      p_frame_valid = pressure_ok;
      p_frame = p_bar;
    }
    if (speed_on && (!last_speed || t - *last_speed >= speed_period_ns)) {
      last_speed = t;
      speed_frame_valid = speed_ok;
      speed_frame = speed_mps;
    }
    if (heartbeat_on && (!last_hb || t - *last_hb >= ms(100))) last_hb = t;
    SupervisorInputs in;
    in.now_ns = t;
    in.pressure_valid = p_frame_valid;
    in.pressure_age_ns = last_p ? t - *last_p : kAgeNever;
    in.pressure_filtered_bar = p_frame;
    in.speed_valid = speed_frame_valid;
    in.speed_age_ns = last_speed ? t - *last_speed : kAgeNever;
    in.speed_mps = speed_frame;
    in.valve_heartbeat_age_ns = last_hb ? t - *last_hb : kAgeNever;
    in.sections_cmd_mask = sup.decision().close_sections ? 0u : requested_sections;
    in.sections_fb_mask = (in.sections_cmd_mask & ~stuck_closed) | stuck_open;
    in.bus_state = bus;
    in.overrun_streak = overrun_streak;
    in.target_rate_lpha = target_lpha;
    in.applied_rate_lpha = applied_lpha;
    in.spray_requested = spray;
    in.valve_response_judged = valve_judged;
    in.valve_not_responding = valve_stuck;
    in.speed_ground_dropout = ground_dropout;
    in.speed_sources_disagree = sources_disagree;
    t += ms(1);
    return sup.step(in);
  }
  // Steps up to and including the step at time `at`; returns that step's decision.
  const SupervisorDecision& step_to(int64_t at) {
    while (t < at) step();
    return step();
  }
  const SupervisorDecision& run_for(int64_t dt) { return step_to(t + dt - ms(1)); }
  bool active(FaultId f) const { return (sup.decision().active_faults & fault_bit(f)) != 0; }
  int64_t now() const { return t - ms(1); }  // time of the last step
};

void expect_control(const SupervisorDecision& d) {
  EXPECT_EQ(d.state, SupervisorState::Spraying);
  EXPECT_TRUE(d.allow_control);
  EXPECT_FALSE(d.motor_stop);
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_FALSE(d.close_sections);
}

TEST(SupervisorTest, HealthyRigSpraysFromTheFirstCycle) {
  Bench b;
  expect_control(b.step());
  const auto& d = b.run_for(ms(2000));
  expect_control(d);
  EXPECT_EQ(d.active_faults, 0u);
  EXPECT_EQ(d.alarms, 0u);
  EXPECT_FALSE(d.hold_setpoint);
  EXPECT_EQ(b.sup.transitions(), 1u);  // Starting -> Spraying
}

TEST(SupervisorTest, StartingWaitsForPressureAndValveThenJudges) {
  Bench b;
  b.pressure_on = false;
  b.heartbeat_on = false;
  auto d = b.step_to(ms(999));
  EXPECT_EQ(d.state, SupervisorState::Starting);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_TRUE(d.close_sections);
  EXPECT_EQ(d.active_faults, 0u);
  d = b.step();  // grace over: the missing inputs are faults now
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::ValveHeartbeatLost);
  EXPECT_TRUE(b.active(FaultId::PressureStale));
}

TEST(SupervisorTest, SprayOffIsStoppedWithSectionsClosed) {
  Bench b;
  b.spray = false;
  const auto& d = b.run_for(ms(10));
  EXPECT_EQ(d.state, SupervisorState::Stopped);
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_FALSE(d.allow_control);
}

TEST(SupervisorTest, PressureStaleHoldsValveThenClosesSectionsAndRecoversWithHysteresis) {
  Bench b;
  b.step_to(ms(100));
  b.pressure_on = false;  // last frame at 100 ms
  EXPECT_EQ(b.step_to(ms(104)).state, SupervisorState::Spraying);
  auto d = b.step_to(ms(105));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::PressureStale);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_FALSE(d.allow_control);
  EXPECT_FALSE(d.close_sections);
  EXPECT_FALSE(b.step_to(ms(599)).close_sections);
  EXPECT_TRUE(b.step_to(ms(600)).close_sections);  // 500 ms of silence
  b.step_to(ms(999));
  b.pressure_on = true;  // first frame again at 1000 ms
  EXPECT_EQ(b.step_to(ms(1099)).state, SupervisorState::Fault);
  expect_control(b.step_to(ms(1100)));  // clear after 100 ms of good pressure
  EXPECT_EQ(b.sup.fault_counts()[static_cast<std::size_t>(FaultId::PressureStale)], 1u);
}

TEST(SupervisorTest, PressureInvalidReactsAsStale) {
  Bench b;
  b.step_to(ms(49));
  b.pressure_ok = false;  // rejected frames from 50 ms on
  EXPECT_FALSE(b.step_to(ms(54)).motor_stop);
  auto d = b.step_to(ms(55));
  EXPECT_EQ(d.cause, FaultId::PressureInvalid);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_FALSE(b.active(FaultId::PressureStale));
  EXPECT_FALSE(b.step_to(ms(548)).close_sections);
  EXPECT_TRUE(b.step_to(ms(549)).close_sections);  // 500 ms after the last good frame (49 ms)
  b.step_to(ms(599));
  b.pressure_ok = true;  // good from 600 ms
  b.step_to(ms(699));
  EXPECT_TRUE(b.active(FaultId::PressureInvalid));
  expect_control(b.step_to(ms(700)));
}

TEST(SupervisorTest, NanPressureMarkedValidIsStillInvalid) {
  Bench b;
  b.step_to(ms(10));
  b.p_bar = std::nan("");
  b.step_to(ms(16));
  EXPECT_TRUE(b.active(FaultId::PressureInvalid));
}

TEST(SupervisorTest, OverPressureDrivesTowardReliefThenHoldsAndClearsAfterOneSecond) {
  Bench b;
  b.step_to(ms(99));
  b.p_bar = 6.5;  // at the limit is not over it
  EXPECT_FALSE(b.step_to(ms(200)).drive_to_relief);
  b.p_bar = 6.6;  // from 201 ms
  EXPECT_FALSE(b.step_to(ms(220)).drive_to_relief);
  auto d = b.step_to(ms(221));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::OverPressure);
  EXPECT_TRUE(d.drive_to_relief);
  EXPECT_DOUBLE_EQ(d.relief_voltage_v, -6.0);
  EXPECT_FALSE(d.motor_stop);
  EXPECT_FALSE(d.allow_control);
  EXPECT_FALSE(d.close_sections);
  b.step_to(ms(299));
  b.p_bar = 6.2;  // below the limit, above the release: still relieving, clear timer running
  d = b.step_to(ms(300));
  EXPECT_TRUE(d.drive_to_relief);
  b.p_bar = 5.9;  // released: hold
  d = b.step_to(ms(400));
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_EQ(b.step_to(ms(1299)).state, SupervisorState::Fault);
  expect_control(b.step_to(ms(1300)));  // 1 s after it fell below 6.5 at 300 ms
}

TEST(SupervisorTest, HardOverPressureClosesSectionsAndLatchesUntilSprayOffOn) {
  Bench b;
  b.step_to(ms(99));
  b.p_bar = 7.0;  // from 100 ms
  EXPECT_FALSE(b.step_to(ms(109)).close_sections);
  auto d = b.step_to(ms(110));
  EXPECT_EQ(d.state, SupervisorState::Safe);
  EXPECT_EQ(d.cause, FaultId::OverPressureHard);
  EXPECT_TRUE(d.drive_to_relief);
  EXPECT_TRUE(d.close_sections);
  b.spray = false;  // toggling while still over the limit does not clear
  b.step_to(ms(200));
  b.spray = true;
  b.p_bar = 3.0;  // from 201 ms
  EXPECT_EQ(b.step_to(ms(5000)).state, SupervisorState::Safe);  // latched
  EXPECT_TRUE(b.sup.decision().motor_stop);
  b.spray = false;
  d = b.step();
  EXPECT_EQ(d.state, SupervisorState::Stopped);
  EXPECT_FALSE(b.active(FaultId::OverPressureHard));
  b.spray = true;
  expect_control(b.step());
}

TEST(SupervisorTest, LatchNeedsTheClearTimeEvenWithSprayOff) {
  Bench b;
  b.step_to(ms(99));
  b.p_bar = 7.0;
  b.step_to(ms(200));
  b.p_bar = 3.0;  // from 201 ms
  b.spray = false;
  EXPECT_EQ(b.step_to(ms(1200)).state, SupervisorState::Safe);
  EXPECT_EQ(b.step_to(ms(1201)).state, SupervisorState::Stopped);
}

TEST(SupervisorTest, SpeedStaleHoldsSetPointForOneSecondThenStopsSpraying) {
  Bench b;
  b.step_to(ms(1000));  // speed frame at 1000 ms, then none
  b.speed_on = false;
  EXPECT_FALSE(b.step_to(ms(1299)).hold_setpoint);
  auto d = b.step_to(ms(1300));
  EXPECT_TRUE(d.hold_setpoint);
  EXPECT_TRUE(d.allow_control);  // still spraying at the held set point
  EXPECT_EQ(d.state, SupervisorState::Spraying);
  EXPECT_EQ(d.alarms, fault_bit(FaultId::SpeedStale));
  EXPECT_FALSE(b.step_to(ms(2299)).close_sections);
  d = b.step_to(ms(2300));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::SpeedStale);
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_EQ(d.alarms, 0u);
  b.step_to(ms(2999));
  b.speed_on = true;  // frames again from 3000 ms
  EXPECT_EQ(b.step_to(ms(3499)).state, SupervisorState::Fault);
  d = b.step_to(ms(3500));
  expect_control(d);
  EXPECT_FALSE(d.hold_setpoint);
}

TEST(SupervisorTest, SpeedInvalidAfterThreeHundredMilliseconds) {
  Bench b;
  b.step_to(ms(999));
  b.speed_ok = false;  // the frame at 1000 ms is an error indication
  EXPECT_FALSE(b.step_to(ms(1299)).hold_setpoint);
  EXPECT_TRUE(b.step_to(ms(1300)).hold_setpoint);
  EXPECT_TRUE(b.active(FaultId::SpeedInvalid));
  EXPECT_FALSE(b.active(FaultId::SpeedStale));
  EXPECT_EQ(b.step_to(ms(2300)).state, SupervisorState::Fault);
}

TEST(SupervisorTest, SpeedBelowMinimumHoldsWithHysteresisAndIsNotAFailure) {
  Bench b;
  b.speed_period_ns = ms(1);
  b.step_to(ms(10));
  b.speed_mps = 0.3;  // at the minimum is enough
  EXPECT_EQ(b.step_to(ms(20)).state, SupervisorState::Spraying);
  b.speed_mps = 0.29;
  auto d = b.step_to(ms(21));
  EXPECT_EQ(d.state, SupervisorState::Holding);
  EXPECT_EQ(d.cause, FaultId::SpeedBelowMinimum);
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_FALSE(d.allow_control);
  b.speed_mps = 0.39;  // between the thresholds: still holding
  EXPECT_EQ(b.step_to(ms(500)).state, SupervisorState::Holding);
  b.speed_mps = 0.4;
  expect_control(b.step_to(ms(501)));
}

TEST(SupervisorTest, ValveHeartbeatLostClosesSectionsAndStopsMotor) {
  Bench b;
  b.step_to(ms(200));  // heartbeat at 200 ms, then none
  b.heartbeat_on = false;
  EXPECT_EQ(b.step_to(ms(549)).state, SupervisorState::Spraying);
  auto d = b.step_to(ms(550));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::ValveHeartbeatLost);
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.motor_stop);
  b.step_to(ms(999));
  b.heartbeat_on = true;  // from 1000 ms
  EXPECT_EQ(b.step_to(ms(1499)).state, SupervisorState::Fault);
  expect_control(b.step_to(ms(1500)));
}

TEST(SupervisorTest, SectionMismatchAlarmsThenClosesAndLatches) {
  Bench b;
  b.step_to(ms(99));
  b.stuck_closed = 0x1;  // from 100 ms
  EXPECT_EQ(b.step_to(ms(599)).alarms, 0u);
  auto d = b.step_to(ms(600));
  EXPECT_EQ(d.alarms, fault_bit(FaultId::SectionMismatch));
  expect_control(d);
  expect_control(b.step_to(ms(2099)));
  d = b.step_to(ms(2100));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::SectionMismatch);
  EXPECT_TRUE(d.close_sections);
  EXPECT_EQ(d.alarms, 0u);
  // Sections now commanded closed and the stuck-closed one agrees, but the fault has latched.
  EXPECT_EQ(b.step_to(ms(5000)).state, SupervisorState::Fault);
  b.spray = false;
  EXPECT_EQ(b.step().state, SupervisorState::Stopped);
  EXPECT_FALSE(b.active(FaultId::SectionMismatch));
}

TEST(SupervisorTest, ShortSectionMismatchClearsByItself) {
  Bench b;
  b.step_to(ms(99));
  b.stuck_open = 0x40;  // from 100 ms, for one second
  b.step_to(ms(1099));
  EXPECT_TRUE(b.active(FaultId::SectionMismatch));
  b.stuck_open = 0;
  EXPECT_TRUE((b.step_to(ms(1599)).alarms & fault_bit(FaultId::SectionMismatch)) != 0);
  expect_control(b.step_to(ms(1600)));
  EXPECT_EQ(b.sup.decision().active_faults, 0u);
}

TEST(SupervisorTest, SectionsWithoutFeedbackAreNotMonitored) {
  SupervisorConfig cfg;
  cfg.section_monitor_mask = 0x3E;
  Bench b(cfg);
  b.stuck_closed = 0x1;
  expect_control(b.step_to(ms(3000)));
}

TEST(SupervisorTest, BusOffIsSafeAndLatches) {
  for (BusState s : {BusState::BusOff, BusState::Down}) {
    Bench b;
    b.step_to(ms(99));
    b.bus = s;
    auto d = b.step();
    EXPECT_EQ(d.state, SupervisorState::Safe);
    EXPECT_EQ(d.cause, FaultId::CanBusOff);
    EXPECT_TRUE(d.motor_stop);
    EXPECT_TRUE(d.close_sections);
    b.bus = BusState::Active;  // from 101 ms
    EXPECT_EQ(b.step_to(ms(3000)).state, SupervisorState::Safe);
    b.spray = false;
    EXPECT_EQ(b.step().state, SupervisorState::Stopped);
    b.spray = true;
    expect_control(b.step());
  }
}

TEST(SupervisorTest, ErrorPassiveIsAnAlarmOnly) {
  Bench b;
  b.step_to(ms(99));
  b.bus = BusState::ErrorPassive;
  auto d = b.step();
  expect_control(d);
  EXPECT_EQ(d.alarms, fault_bit(FaultId::CanErrorPassive));
  b.bus = BusState::Active;  // from 101 ms
  EXPECT_NE(b.step_to(ms(1100)).alarms, 0u);
  EXPECT_EQ(b.step_to(ms(1101)).alarms, 0u);
}

TEST(SupervisorTest, OverrunStreakIsSafeAndLatches) {
  Bench b;
  b.step_to(ms(99));
  b.overrun_streak = 9;
  expect_control(b.step());
  b.overrun_streak = 10;
  auto d = b.step();
  EXPECT_EQ(d.state, SupervisorState::Safe);
  EXPECT_EQ(d.cause, FaultId::OverrunStreak);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_TRUE(d.close_sections);
  b.overrun_streak = 0;
  EXPECT_EQ(b.step_to(ms(5000)).state, SupervisorState::Safe);
  b.spray = false;
  b.step();
  b.spray = true;
  expect_control(b.step());
}

TEST(SupervisorTest, OffRateAlarmsAfterFiveSecondsOnly) {
  Bench b;
  b.step_to(ms(99));
  b.applied_lpha = 190;  // exactly 5 %: within tolerance
  expect_control(b.step_to(ms(6000)));
  EXPECT_EQ(b.sup.decision().alarms, 0u);
  b.applied_lpha = 189;  // from 6001 ms
  EXPECT_EQ(b.step_to(ms(11000)).alarms, 0u);
  auto d = b.step_to(ms(11001));
  EXPECT_EQ(d.alarms, fault_bit(FaultId::OffRate));
  expect_control(d);
  b.applied_lpha = 200;  // from 11002 ms
  EXPECT_NE(b.step_to(ms(12001)).alarms, 0u);
  EXPECT_EQ(b.step_to(ms(12002)).alarms, 0u);
}

// The speed fusion's warnings inform: spraying goes on, the law runs, the sections stay open.
TEST(SupervisorTest, SpeedFusionWarningsAreAlarmsThatChangeNothing) {
  Bench b;
  b.run_for(ms(1100));
  ASSERT_EQ(b.sup.state(), SupervisorState::Spraying);
  const uint32_t transitions = b.sup.transitions();
  b.ground_dropout = true;
  b.sources_disagree = true;
  auto d = b.run_for(ms(500));
  const uint32_t both = fault_bit(FaultId::SpeedGroundDropout) | fault_bit(FaultId::SpeedSourcesDisagree);
  EXPECT_EQ(d.active_faults, both);
  EXPECT_EQ(d.alarms, both);
  EXPECT_EQ(d.state, SupervisorState::Spraying);
  EXPECT_EQ(d.cause, FaultId::Count);
  expect_control(d);
  EXPECT_EQ(b.sup.transitions(), transitions);
  b.ground_dropout = false;
  b.sources_disagree = false;
  d = b.run_for(ms(2));
  EXPECT_EQ(d.active_faults, 0u) << "cleared as soon as the fusion clears them";
}

TEST(SupervisorTest, OffRateIsNotJudgedWhileNotSpraying) {
  Bench b;
  b.spray = false;
  b.applied_lpha = 0;
  b.step_to(ms(10000));
  EXPECT_FALSE(b.active(FaultId::OffRate));
}

TEST(SupervisorTest, EventsAndCountersRecordTransitionsAndFaults) {
  Bench b;
  b.step_to(ms(99));
  b.bus = BusState::BusOff;
  b.step();
  std::array<SupervisorEvent, 8> ev{};
  const std::size_t n = b.sup.drain_events(ev);
  ASSERT_EQ(n, 3u);
  EXPECT_EQ(ev[0].kind, SupervisorEvent::Kind::StateChange);
  EXPECT_EQ(ev[0].to, SupervisorState::Spraying);
  EXPECT_EQ(ev[1].kind, SupervisorEvent::Kind::FaultRaised);
  EXPECT_EQ(ev[1].fault, FaultId::CanBusOff);
  EXPECT_EQ(ev[1].t_ns, ms(100));
  EXPECT_EQ(ev[2].kind, SupervisorEvent::Kind::StateChange);
  EXPECT_EQ(ev[2].from, SupervisorState::Spraying);
  EXPECT_EQ(ev[2].to, SupervisorState::Safe);
  EXPECT_EQ(ev[2].fault, FaultId::CanBusOff);
  EXPECT_EQ(b.sup.pending_events(), 0u);
  EXPECT_EQ(b.sup.transitions(), 2u);
  EXPECT_EQ(b.sup.fault_counts()[static_cast<std::size_t>(FaultId::CanBusOff)], 1u);
  b.sup.reset();
  EXPECT_EQ(b.sup.transitions(), 0u);
  EXPECT_EQ(b.sup.state(), SupervisorState::Starting);
  EXPECT_EQ(b.sup.fault_counts()[static_cast<std::size_t>(FaultId::CanBusOff)], 0u);
}

TEST(SupervisorTest, EventLogOverwritesOldestWhenFull) {
  Bench b;
  b.step();
  for (int i = 0; i < 40; ++i) {  // 80 events: raised + cleared
    b.bus = BusState::ErrorPassive;
    b.step();
    b.bus = BusState::Active;
    b.run_for(ms(1001));
  }
  EXPECT_EQ(b.sup.pending_events(), Supervisor::kEventCapacity);
  EXPECT_EQ(b.sup.events_dropped(), 81u - Supervisor::kEventCapacity);
  std::array<SupervisorEvent, Supervisor::kEventCapacity> ev{};
  ASSERT_EQ(b.sup.drain_events(ev), Supervisor::kEventCapacity);
  EXPECT_EQ(ev.back().kind, SupervisorEvent::Kind::FaultCleared);
  EXPECT_LT(ev.front().t_ns, ev.back().t_ns);
}

TEST(SupervisorTest, ExactlyOneValveModeEveryCycle) {
  Bench b;
  auto check = [&](const SupervisorDecision& d) {
    EXPECT_EQ(int{d.allow_control} + int{d.motor_stop} + int{d.drive_to_relief}, 1);
  };
  check(b.step_to(ms(100)));
  b.p_bar = 7.0;
  for (int i = 0; i < 50; ++i) check(b.step());
  b.bus = BusState::BusOff;
  b.heartbeat_on = false;
  for (int i = 0; i < 500; ++i) check(b.step());
}

TEST(SupervisorConfigValidateTest, RejectsInconsistentLimitsNamingTheField) {
  SupervisorConfig c;
  c.hard_limit_bar = 6.0;
  try {
    validate(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SupervisorConfig.hard_limit_bar (6) must be above soft_limit_bar (6.5)");
  }
  c = {};
  c.speed_resume_mps = 0.2;
  EXPECT_THROW(Supervisor{c}, std::invalid_argument);
  c = {};
  c.relief_voltage_v = 0;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = {};
  c.pressure_clear_ns = -1;
  EXPECT_THROW(validate(c), std::invalid_argument);
  EXPECT_NO_THROW(validate(SupervisorConfig{}));
}

// --- The fault table drives a detection test per row ---------------------------------------

TEST(SupervisorFaultTableTest, HasEveryFaultOnceInOrder) {
  const auto table = supervisor_fault_table();
  ASSERT_EQ(table.size(), kFaultCount);
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    EXPECT_EQ(static_cast<std::size_t>(table[i].fault), i);
    EXPECT_FALSE(table[i].detection.empty());
    EXPECT_FALSE(table[i].reaction.empty());
  }
  const std::string md = supervisor_fault_table_markdown();
  EXPECT_NE(md.find("| over_pressure_hard | filtered p > hard_limit_bar for the deadline | 10 ms "
                    "| 1000 ms |"),
            std::string::npos)
      << md;
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), static_cast<long>(kFaultCount + 2));
}

// Each inducer starts the fault's condition on a healthy bench and returns the time from which
// the deadline counts (the condition's first cycle, or the last frame for an age).
using Inducer = std::function<int64_t(Bench&)>;
const std::map<FaultId, Inducer>& inducers() {
  static const std::map<FaultId, Inducer> m{
      {FaultId::PressureStale, [](Bench& b) { b.pressure_on = false; return *b.last_p; }},
      {FaultId::PressureInvalid, [](Bench& b) { b.pressure_ok = false; return b.t; }},
      {FaultId::OverPressure, [](Bench& b) { b.p_bar = 6.8; return b.t; }},
      {FaultId::OverPressureHard, [](Bench& b) { b.p_bar = 7.0; return b.t; }},
      {FaultId::SpeedStale, [](Bench& b) { b.speed_on = false; return *b.last_speed; }},
      {FaultId::SpeedInvalid,
       [](Bench& b) { b.speed_ok = false; return *b.last_speed + b.speed_period_ns; }},
      {FaultId::SpeedBelowMinimum,
       [](Bench& b) { b.speed_mps = 0.1; return *b.last_speed + b.speed_period_ns; }},
      {FaultId::ValveHeartbeatLost, [](Bench& b) { b.heartbeat_on = false; return *b.last_hb; }},
      {FaultId::SectionMismatch, [](Bench& b) { b.stuck_open = 0x100; return b.t; }},
      {FaultId::CanBusOff, [](Bench& b) { b.bus = BusState::BusOff; return b.t; }},
      {FaultId::CanErrorPassive, [](Bench& b) { b.bus = BusState::ErrorPassive; return b.t; }},
      {FaultId::OverrunStreak, [](Bench& b) { b.overrun_streak = 10; return b.t; }},
      {FaultId::OffRate, [](Bench& b) { b.applied_lpha = 150; return b.t; }},
      {FaultId::ValveNotResponding, [](Bench& b) { b.valve_stuck = true; return b.t; }},
      {FaultId::SpeedGroundDropout, [](Bench& b) { b.ground_dropout = true; return b.t; }},
      {FaultId::SpeedSourcesDisagree, [](Bench& b) { b.sources_disagree = true; return b.t; }},
  };
  return m;
}

class FaultRowTest : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FaultRowTest, DetectedAtTheDeadlineNotBefore) {
  const FaultTableRow& row = supervisor_fault_table()[GetParam()];
  SCOPED_TRACE(std::string(to_string(row.fault)));
  const SupervisorConfig cfg;
  Bench b(cfg);
  b.step_to(ms(1050));
  ASSERT_EQ(b.sup.decision().active_faults, 0u);
  ASSERT_EQ(inducers().count(row.fault), 1u);
  const int64_t from = inducers().at(row.fault)(b);
  const int64_t deadline = row.deadline_ns != nullptr ? cfg.*(row.deadline_ns) : 0;
  if (from + deadline - ms(1) >= b.t) {
    b.step_to(from + deadline - ms(1));
    EXPECT_FALSE(b.active(row.fault)) << "detected before the deadline";
  }
  b.step_to(from + deadline);
  EXPECT_TRUE(b.active(row.fault)) << "not detected at the deadline";
  EXPECT_EQ(b.sup.fault_counts()[GetParam()], 1u);
}

INSTANTIATE_TEST_SUITE_P(AllFaults, FaultRowTest, ::testing::Range<std::size_t>(0, kFaultCount),
                         [](const auto& param_info) {
                           return std::string(to_string(static_cast<FaultId>(param_info.param)));
                         });

}  // namespace
}  // namespace spray::daemon

namespace spray::daemon {
namespace {

// The operator acknowledges a latched fault by switching spraying off once its condition has gone.
// A quick off/on within the clear time counts: the fault clears when the clear time has passed.
TEST(SupervisorTest, AQuickOffOnAfterTheConditionWentClearsALatchedFaultAtItsClearTime) {
  Bench b;
  b.run_for(ms(1100));
  b.bus = BusState::BusOff;
  b.run_for(ms(100));
  ASSERT_TRUE(b.active(FaultId::CanBusOff));
  b.bus = BusState::Active;
  const int64_t back = b.t;
  b.run_for(ms(200));
  b.spray = false;  // off for 50 ms, then on again, 250 ms after the bus came back
  b.run_for(ms(50));
  b.spray = true;
  b.step_to(back + SupervisorConfig{}.bus_clear_ns - ms(2));
  EXPECT_TRUE(b.active(FaultId::CanBusOff)) << "not before its clear time";
  b.step_to(back + SupervisorConfig{}.bus_clear_ns + ms(1));
  EXPECT_FALSE(b.active(FaultId::CanBusOff));
  expect_control(b.run_for(ms(10)));
}

TEST(SupervisorTest, AnOffOnWhileTheConditionLastsDoesNotAcknowledgeALatchedFault) {
  Bench b;
  b.run_for(ms(1100));
  b.bus = BusState::BusOff;
  b.run_for(ms(100));
  b.spray = false;  // while still bus-off
  b.run_for(ms(50));
  b.spray = true;
  b.run_for(ms(100));
  b.bus = BusState::Active;
  auto d = b.run_for(SupervisorConfig{}.bus_clear_ns + ms(500));
  EXPECT_TRUE(b.active(FaultId::CanBusOff)) << "acknowledged before the condition went";
  EXPECT_EQ(d.state, SupervisorState::Safe);
  b.spray = false;
  b.run_for(ms(5));
  EXPECT_FALSE(b.active(FaultId::CanBusOff));
}

// A valve that is driven and does not move: the motor stops (no law, no relief drive into it),
// the sections stay as they are, the operator is told; it stays latched until spraying is
// switched off and on, which retries the valve.
TEST(SupervisorTest, ValveNotRespondingStopsTheMotorKeepsTheSectionsAndLatches) {
  Bench b;
  b.run_for(ms(1100));
  b.valve_stuck = true;
  auto d = b.run_for(SupervisorConfig{}.valve_not_responding_ns + ms(1));
  ASSERT_TRUE(b.active(FaultId::ValveNotResponding));
  EXPECT_EQ(d.state, SupervisorState::Fault);
  EXPECT_EQ(d.cause, FaultId::ValveNotResponding);
  EXPECT_TRUE(d.motor_stop);
  EXPECT_FALSE(d.allow_control);
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_FALSE(d.close_sections);
  // With the motor stopped nothing is driven: the monitor says "fine" again, but it is latched.
  b.valve_stuck = false;
  d = b.run_for(ms(3000));
  EXPECT_TRUE(b.active(FaultId::ValveNotResponding));
  EXPECT_TRUE(d.motor_stop);
  b.spray = false;
  b.run_for(ms(10));
  EXPECT_FALSE(b.active(FaultId::ValveNotResponding));
  b.spray = true;
  expect_control(b.run_for(ms(10)));
}

TEST(SupervisorTest, ValveNotRespondingIsNeitherRaisedNorClearedWhenNotJudged) {
  Bench b;
  b.run_for(ms(1100));
  b.valve_stuck = true;
  b.valve_judged = false;  // e.g. the pressure outside the map's band
  b.run_for(ms(2000));
  EXPECT_FALSE(b.active(FaultId::ValveNotResponding));
  b.valve_judged = true;
  b.run_for(SupervisorConfig{}.valve_not_responding_ns + ms(1));
  ASSERT_TRUE(b.active(FaultId::ValveNotResponding));
  b.valve_stuck = false;
  b.valve_judged = false;
  b.spray = false;
  b.run_for(ms(3000));
  EXPECT_TRUE(b.active(FaultId::ValveNotResponding)) << "an unknown condition does not clear";
}

TEST(SupervisorTest, AValveThatDoesNotRespondIsNotDrivenTowardRelief) {
  Bench b;
  b.run_for(ms(1100));
  b.valve_stuck = true;
  b.run_for(SupervisorConfig{}.valve_not_responding_ns + ms(1));
  b.p_bar = 6.8;  // over the soft limit: would drive toward relief
  auto d = b.run_for(ms(100));
  EXPECT_TRUE(b.active(FaultId::OverPressure));
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_TRUE(d.motor_stop);
  // Spraying off closes the sections: no unload drive either.
  b.spray = false;
  b.p_bar = 7.0;
  d = b.run_for(ms(50));
  EXPECT_TRUE(d.close_sections);
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_TRUE(d.motor_stop);
}

// Closing every section with a constant-flow pump sends the pressure to the check valve at once:
// the supervisor unloads (relief) instead of latching a hard over-pressure it caused itself.
TEST(SupervisorTest, ClosingTheSectionsUnloadsThePumpWithoutLatchingOverPressure) {
  Bench b;
  b.run_for(ms(500));
  b.spray = false;      // operator switches spraying off: the sections close
  b.step();
  b.p_bar = 7.0;        // the check valve
  auto d = b.run_for(ms(50));
  EXPECT_EQ(d.state, SupervisorState::Stopped);
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.drive_to_relief);
  EXPECT_LT(d.relief_voltage_v, 0.0);
  EXPECT_FALSE(b.active(FaultId::OverPressureHard));
  EXPECT_FALSE(b.active(FaultId::OverPressure));
  b.p_bar = 5.5;        // unloaded below relief_release_bar: hold
  d = b.run_for(ms(20));
  EXPECT_FALSE(d.drive_to_relief);
  EXPECT_TRUE(d.motor_stop);
  // Had it stayed at the check valve past the unload window, that would be a fault after all.
  b.p_bar = 7.0;
  d = b.run_for(SupervisorConfig{}.unload_ns + ms(50));
  EXPECT_TRUE(b.active(FaultId::OverPressureHard));
  EXPECT_EQ(d.state, SupervisorState::Safe);
}

TEST(SupervisorTest, UnloadIsBlindWhenThePressureIsUnknown) {
  Bench b;
  b.run_for(ms(500));
  b.heartbeat_on = false;
  b.pressure_on = false;
  // Heartbeat lost after 350 ms: sections close; the pressure is stale, so relief is blind.
  const auto& d = b.run_for(ms(400));
  EXPECT_TRUE(d.close_sections);
  EXPECT_TRUE(d.drive_to_relief);
}

}  // namespace
}  // namespace spray::daemon
