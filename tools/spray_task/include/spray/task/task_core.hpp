#pragma once
// spray-task's logic without DDS, gpsd or clocks: GNSS fixes and the daemon's Telemetry/Status
// in, section and rate commands (each with the time it must be sent) and the task's state out.
// The host feeds it host time (CLOCK_REALTIME seconds); the same core runs in tests.
//
//  - fixes go through the GNSS monitor (spray/gnss/gnss_monitor.hpp); the planner runs only on
//    a usable fix; while holding, nothing changes; once closed, every section is commanded off;
//  - coverage is painted from the sections' ACTUAL state (Telemetry's feedback mask) between
//    successive usable fixes;
//  - the planner's switches ("mask at T", "rate from T") go out as the daemon's time-tagged
//    commands (SECTIONS_AT / TARGET_RATE_AT, T on CLOCK_REALTIME), released at T − (the daemon's
//    lead + a DDS allowance) so that they arrive before the daemon must act on them; the daemon
//    then switches the valves at T. The fallback (timed = false) sends plain commands at T − lead;
//  - the operator always wins: a section or the master turned off by hand stays off.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "spray/field/coverage_map.hpp"
#include "spray/field/section_planner.hpp"
#include "spray/field/shared_coverage.hpp"
#include "spray/gnss/gnss_fix.hpp"
#include "spray/gnss/gnss_monitor.hpp"

namespace spray::task {

struct TaskConfig {
  gnss::MonitorConfig gnss;
  field::Leads leads;               // fallback until the daemon's Status gives one
  double gnss_latency_s = 0.0;      // fix time = arrival − this
  bool timed = true;                // SECTIONS_AT / TARGET_RATE_AT; false: plain at T − lead
  double dds_allowance_s = 0.05;    // timed: sent this much before the daemon's lead (DDS + our poll)
  double coverage_cell_m = 0.1;
  double area_every_s = 1.0;        // how often the covered area is recounted
};

// A command for the daemon: sections mask or target rate, to be sent at send_t_s.
struct TaskCommand {
  enum class Kind : uint8_t { Sections, TargetRate } kind = Kind::Sections;
  double send_t_s = 0.0;
  double at_t_s = 0.0;      // when it should take effect (T)
  uint64_t mask = 0;
  double rate_lpha = 0.0;
  bool timed = false;       // SECTIONS_AT / TARGET_RATE_AT with at_ns = realtime_ns(at_t_s)
};

// T → the Command's at_ns. spray-task's time base is CLOCK_REALTIME in seconds (Unix time, UTC
// without leap seconds: the time base of gpsd's fix times too), so this is a unit change, rounded
// to the ns; a time that is not finite or not after 1970 maps to 0 (the daemon applies it at once).
int64_t realtime_ns(double t_s) noexcept;
// The time a command must be sent by so that the daemon has `lead_s` (its Status lead) plus
// `allowance_s` (the DDS latency and spray-task's own loop) before T.
inline double release_time_s(double at_t_s, double lead_s, double allowance_s) noexcept {
  return at_t_s - lead_s - allowance_s;
}

struct TaskSnapshot {
  field::SectionMode mode = field::SectionMode::Auto;
  gnss::GnssState gnss_state = gnss::GnssState::kClosed;
  gnss::GnssReason gnss_reason = gnss::GnssReason::kNoFixYet;
  gnss::FixQuality quality = gnss::FixQuality::kNone;
  uint32_t gnss_faults = 0;
  double eph_m = 0.0, hold_left_m = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0, track_deg = 0.0, speed_mps = 0.0;
  field::Vec2 antenna{};
  double heading_rad = 0.0;
  bool have_position = false;
  uint64_t cmd_mask = 0, fb_mask = 0, operator_off = 0;
  bool master_on = true;
  double target_rate_lpha = 0.0;
  double area_total_m2 = 0.0, area_done_m2 = 0.0, volume_l = 0.0, odometer_m = 0.0;
  uint32_t commands_sent = 0;
  uint32_t commands_timed = 0;  // of them, SECTIONS_AT / TARGET_RATE_AT
  // What TaskState shows as the mode: manual once the operator has taken a section (switched it
  // off by hand) or with --manual; the planner still switches the sections left to it.
  bool shown_manual() const { return mode == field::SectionMode::Manual || operator_off != 0; }
};

class TaskCore {
 public:
  // map and boom must outlive the core.
  TaskCore(const field::FieldMap& map, const field::BoomFootprint& boom,
           const field::SectionControlParams& params, const TaskConfig& config);

  // A fix at host time t_s; pos in the local frame and heading (grid north) already converted.
  void on_fix(double t_s, const gnss::GnssFix& fix, field::Vec2 pos, double heading_rad);
  // Daemon Telemetry: ground speed, the valves' actual state and the applied rate.
  void on_telemetry(double t_s, double speed_mps, uint64_t fb_mask, double applied_rate_lpha);
  // The daemon's lead (Status); negative values keep the configured ones.
  void set_leads(double open_s, double close_s, double rate_s);
  // An operator's command seen on the bus (not our own): sections mask or master switch.
  void on_operator_sections(uint64_t mask);
  void on_operator_master(bool on);
  void set_mode(field::SectionMode mode) { op_.mode = mode; }

  // Advances time: staleness, hold distance; returns the commands due by t_s (oldest first).
  std::vector<TaskCommand> due(double t_s);
  const TaskSnapshot& snapshot() const { return snap_; }
  const field::CoverageMap& coverage() const { return coverage_; }
  // Two sprayers, one field: the other rigs' coverage of this job, painted as covered; and the
  // quads this rig painted since the last call, for the Coverage topic.
  void paint_peer(const std::vector<field::SwathQuad>& quads);
  std::vector<field::SwathQuad> take_painted();

 private:
  void enqueue(const field::PlanOutput& plan);
  void close_all(double t_s);
  void recount_area();
  void sync_gnss();
  uint64_t all_mask() const;
  double allowance() const { return config_.timed ? config_.dds_allowance_s : 0.0; }
  field::Leads plan_leads() const;  // what the planner must look ahead by: the send lead

  const field::FieldMap& map_;
  const field::BoomFootprint& boom_;
  field::SectionControlParams params_;
  std::optional<field::SectionPlanner> planner_;  // re-made after a close-all: it knows only its own wishes
  TaskConfig config_;
  gnss::GnssMonitor monitor_;
  field::CoverageMap coverage_;
  field::OperatorInput op_;
  std::deque<TaskCommand> pending_;
  TaskSnapshot snap_;
  std::optional<field::Vec2> last_pos_;
  double last_heading_ = 0.0;
  double last_telemetry_t_ = -1.0, last_area_t_ = -1e300;
  bool closed_sent_ = false;
  std::vector<field::SwathQuad> painted_;  // two sprayers, one field
};

}  // namespace spray::task
