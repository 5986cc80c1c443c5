#pragma once
// spray-rig-sim: the simulated rig of spray-rigd --sim (sim::SimWorld: plant, vehicle, CAN nodes,
// plant-truth metrics) as a process of its own on a real CAN bus, so the daemon can be tested
// as it runs on the vehicle (hardware-in-the-loop on vcan). It cannot see the daemon's set point
// directly: it holds the last one of the daemon's RigStatus broadcast (10 Hz) for the metrics,
// and takes the operator's intent (target rate, spray on/off) from the scenario.
#include <atomic>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "spray/can/can_bus.hpp"
#include "spray/can/can_filter.hpp"
#include "spray/can/dbc.hpp"
#include "spray/can/devices/rig_status.hpp"
#include "spray/sim/scenario_player.hpp"
#include "spray/sim/sim_world.hpp"

namespace spray::rigsim {

// Kernel receive filters of the rig side: every DBC message `daemon_node` transmits (exact id:
// the daemon has one source address). Throws std::invalid_argument when it transmits none.
std::vector<can::CanFilter> daemon_filters(const can::DbcDatabase& db, const std::string& daemon_node);

// A CanBus in front of another that decodes the daemon's RigStatus as frames pass to the
// simulated nodes (which ignore it). RT-safe: no allocation, never blocks.
class StatusTap final : public can::CanBus {
 public:
  StatusTap(can::CanBus& inner, const can::DbcDatabase& db, const can::RigStatusConfig& status);
  can::SendResult send(const can::CanFrame& frame) override { return inner_.send(frame); }
  std::size_t receive(std::span<can::CanFrame> out) override;
  can::BusState state() const override { return inner_.state(); }
  const can::CanBusStats& stats() const override { return inner_.stats(); }
  void service(int64_t now_ns) override { inner_.service(now_ns); }

  // The set point of the last accepted RigStatus; NaN before the first (or "not available").
  double set_point_bar() const noexcept { return set_point_bar_; }
  const std::optional<can::RigStatus>& last_status() const noexcept { return last_; }
  uint64_t status_frames() const noexcept { return status_frames_; }
  uint64_t status_rejects() const noexcept { return status_rejects_; }
  int64_t first_status_ns() const noexcept { return first_status_ns_; }  // frame stamp; 0: none

 private:
  can::CanBus& inner_;
  can::RigStatusCodec codec_;
  std::optional<can::RigStatus> last_;
  double set_point_bar_ = std::numeric_limits<double>::quiet_NaN();
  uint64_t status_frames_ = 0, status_rejects_ = 0;
  int64_t first_status_ns_ = 0;
};

// One cycle of the rig: the world steps (the nodes take the daemon's commands and send what is
// due), then the metrics record the plant's truth against the held set point while the scenario
// runs. Clock-agnostic (unit tests drive it in simulated time). No allocation in cycle().
class RigSimCore {
 public:
  // `scenario` may be null (default speed, no target rate: dose figures not applicable).
  // duration_s > 0 sizes the metrics; metrics stop at the scenario's end when there is one.
  RigSimCore(const sim::SimConfig& sim, const can::DbcDatabase& db,
             const can::RigStatusConfig& status, can::CanBus& bus, const sim::Scenario* scenario,
             double duration_s, double dt_s);
  void cycle(int64_t now_ns) noexcept;

  double time_s(int64_t now_ns) const noexcept { return world_.time_s(now_ns); }
  sim::SimWorld& world() noexcept { return world_; }
  const sim::SimWorld& world() const noexcept { return world_; }
  const StatusTap& tap() const noexcept { return tap_; }
  uint64_t cycles() const noexcept { return cycles_; }
  uint64_t recorded() const noexcept { return recorded_; }

 private:
  StatusTap tap_;
  sim::SimWorld world_;
  std::optional<sim::ScenarioPlayer> player_;
  uint64_t cycles_ = 0, recorded_ = 0;
};

struct RigSimOptions {
  std::string config;            // rig TOML (the daemon's): [sim], [can] dbc, [loop] rate
  std::vector<std::string> sets; // dotted.key=value overrides, as spray-rigd --set
  std::string can;               // interface; empty: the config's can.interface
  std::string scenario;          // file; empty: default speed, no operator intent
  double duration_s = -1;        // < 0: the scenario's length (without one: until stopped)
  std::string report;            // JSON file; empty: none
  std::string daemon_node = "SprayRigD";
  int priority = -1;             // SCHED_FIFO priority; -1: one below the daemon's loop.priority
  bool realtime = true;          // false: no SCHED_FIFO / mlockall attempt at all
  bool quiet = false;
  // > 0: hold the scenario clock (send nothing) until the daemon's first frame arrives, at most
  // this many seconds (then std::runtime_error), so both play the scenario from the same instant.
  double wait_for_daemon_s = 0;
  // --fault KIND@AT[:FOR] (rig_faults.hpp): device faults on the scenario clock, with markers.
  std::vector<std::string> faults;
  std::atomic<bool>* stop = nullptr;  // external stop flag; null: SIGINT/SIGTERM
};

struct RigSimOutcome {
  int exit_code = 0;
  nlohmann::json report;
};

// The process: config, SocketCAN bus, 1 kHz wall-clock loop (catching up missed cycles so the
// plant keeps real time), report. Throws daemon::ConfigError, can::DbcError,
// std::invalid_argument (bad settings) or std::runtime_error / std::system_error (bus, files).
RigSimOutcome run_rig_sim(const RigSimOptions& options);

}  // namespace spray::rigsim
