#pragma once
// What runs in the loop thread beside the control loop when there is no vehicle: the simulated
// rig on an in-process bus (--sim), or a recorded field log (--replay). Both drive the operator
// from a scenario file when one is given.
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "spray/can/candump_log.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/daemon/loop_runner.hpp"
#include "spray/sim/scenario_player.hpp"
#include "spray/sim/sim_world.hpp"
#include "spray/sim/speed_figures.hpp"

namespace spray::daemon {

// Turns the scenario's operator actions into OperatorCommands when they change.
class ScenarioOperator {
 public:
  explicit ScenarioOperator(const sim::Scenario& scenario) : player_(scenario) {}
  void drive(double t_s, ControlLoop& loop) noexcept;
  const sim::ScenarioPlayer& player() const noexcept { return player_; }

 private:
  sim::ScenarioPlayer player_;
  bool first_ = true;
  sim::ScenarioSample prev_{};
  uint32_t seq_ = 0x10000000u;  // numbered apart from DDS commands
};

class SimCoSimulation final : public CycleHooks {
 public:
  SimCoSimulation(const sim::SimConfig& config, const can::DbcDatabase& db,
                  can::VirtualCanBus& hub, const sim::Scenario* scenario, double duration_s,
                  double dt_s);
  void before_cycle(int64_t now_ns, ControlLoop& loop) noexcept override;
  void after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept override;
  sim::SimWorld& world() noexcept { return world_; }
  const sim::SpeedFigures& speed_figures() const noexcept { return speed_; }
  // Called before every cycle with the simulated time (fault injection in tests).
  void set_script(std::function<void(double, sim::SimWorld&)> script) { script_ = std::move(script); }

 private:
  can::VirtualCanBus& hub_;
  sim::SimWorld world_;
  std::optional<ScenarioOperator> operator_;
  std::function<void(double, sim::SimWorld&)> script_;
  sim::SpeedFigures speed_;
  double dt_s_;
  double v_true_prev_mps_ = 0.0;  // speed fusion diagnosis: the true acceleration
};

// A CanBus that plays a candump log in simulated time: frames are delivered once the clock
// reaches their timestamp. Frames the daemon itself sent in the recording (valve and section
// commands, its status broadcast) are not delivered but kept, to compare with what it commands
// now. What it sends is captured. Loaded at start-up; receive()/send() do not allocate.
class ReplayBus final : public can::CanBus {
 public:
  ReplayBus(std::vector<can::CandumpEntry> entries, std::vector<can::MessageRef> own_messages,
            std::size_t send_capacity);
  can::SendResult send(const can::CanFrame& frame) override;
  std::size_t receive(std::span<can::CanFrame> out) override;
  can::BusState state() const override { return can::BusState::Active; }
  const can::CanBusStats& stats() const override { return stats_; }
  void set_time_ns(int64_t t) noexcept { now_ns_ = t; }
  int64_t first_timestamp_ns() const noexcept;
  int64_t last_timestamp_ns() const noexcept;
  bool exhausted() const noexcept { return next_ >= input_.size(); }
  const std::vector<can::CanFrame>& recorded_commands() const noexcept { return recorded_; }
  const std::vector<can::CanFrame>& sent() const noexcept { return sent_; }
  uint64_t send_overflow() const noexcept { return send_overflow_; }

 private:
  std::vector<can::CanFrame> input_;
  std::vector<can::CanFrame> recorded_;
  std::vector<can::CanFrame> sent_;
  std::size_t next_ = 0;
  int64_t now_ns_ = 0;
  uint64_t send_overflow_ = 0;
  can::CanBusStats stats_{};
};

class ReplayCoSimulation final : public CycleHooks {
 public:
  ReplayCoSimulation(ReplayBus& bus, const sim::Scenario* scenario, int64_t t0_ns);
  void before_cycle(int64_t now_ns, ControlLoop& loop) noexcept override;
  void after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept override;
  bool finished(int64_t now_ns) const noexcept override;

 private:
  ReplayBus& bus_;
  std::optional<ScenarioOperator> operator_;
  int64_t t0_ns_;
};

}  // namespace spray::daemon
