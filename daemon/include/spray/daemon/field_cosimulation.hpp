#pragma once
// spray-rigd --sim --job FILE: the simulated rig drives a field. The vehicle follows the job's
// route (true pose from its true travelled distance); a simulated GNSS receiver (noise and fix
// rate from the job's [gnss]) feeds the field planner, which stands in for spray-task: it paints
// its coverage from the sections' end-position feedback and sends time-tagged commands
// (SectionsAt / TargetRateAt) through ControlLoop::apply, the path DDS commands take. The
// figures come from the simulator's true pose and true valve fractions (field/field_truth.hpp).
// Runs in simulated time in the loop thread; the planner's and the recorder's allocations are
// theirs, not the loop's (the counter is paused around them: on the vehicle they are another
// process). With [dds] enabled its planner shares its coverage with other rigs on the domain
// (two sprayers, one field: set_coverage_share, docs/record.md).
#include <cstdint>
#include <functional>
#include <memory>
#include <random>

#include <nlohmann/json.hpp>
#include <readerwriterqueue/readerwriterqueue.h>

#include "spray/can/virtual_can_bus.hpp"
#include "spray/daemon/loop_runner.hpp"
#include "spray/field/field_truth.hpp"
#include "spray/field/io/job_file.hpp"
#include "spray/field/route.hpp"
#include "spray/field/section_planner.hpp"
#include "spray/field/shared_coverage.hpp"
#include "spray/record/as_applied.hpp"
#include "spray/record/job_record.hpp"
#include "spray/sim/sim_world.hpp"

namespace spray::daemon {

// The route's speed profile as a scenario for the simulated vehicle (rate control, no operator).
sim::Scenario field_scenario(const field::io::Job& job, double accel_mps2 = 0.5);

class FieldCoSimulation final : public CycleHooks {
 public:
  FieldCoSimulation(const sim::SimConfig& config, const can::DbcDatabase& db,
                    can::VirtualCanBus& hub, const field::io::Job& job, double dt_s);
  void before_cycle(int64_t now_ns, ControlLoop& loop) noexcept override;
  void after_cycle(int64_t now_ns, const ControlLoop& loop) noexcept override;
  bool finished(int64_t now_ns) const noexcept override;

  sim::SimWorld& world() noexcept { return world_; }
  double duration_s() const noexcept { return scenario_.duration_s; }
  // The report's "field" object; `loop` gives the model the hydraulic floor is computed on.
  nlohmann::json report(const ControlLoop& loop) const;
  const field::FieldTruth& truth() const noexcept { return *truth_; }
  // The map for tools/field-job.sh's plot (local frame): boundary, zones, route, as-applied
  // rate, and overlap / skip / outside points on a 0.5 m grid.
  void write_map_json(const std::string& path) const;

  // --record: one AsAppliedSample per GNSS fix (measured pressure and speed, SectionFeedback, the
  // fix the planner used) into `q`, which a writer thread drains; t0_unix_s is the UTC time of
  // simulated t = 0. fix_quality: the GGA quality the simulated receiver reports.
  using RecordQueue = moodycamel::ReaderWriterQueue<record::AsAppliedSample>;
  void set_record_queue(RecordQueue* q, double t0_unix_s, int fix_quality) noexcept;
  uint64_t record_dropped() const noexcept { return record_dropped_; }
  // --record: the supervisor's faults as they are raised and cleared (UTC time, FaultId), for
  // the job record's faults; watched every cycle (a compare of the active-fault bits).
  struct RecordFault {
    double t_s;
    uint8_t fault;  // FaultId
    bool raised;
  };
  using RecordFaultQueue = moodycamel::ReaderWriterQueue<RecordFault>;
  void set_record_fault_queue(RecordFaultQueue* q) noexcept { record_faults_q_ = q; }
  // In-process fault injection (tests): called before every simulated cycle. Must not allocate.
  void set_script(std::function<void(double t_s, sim::SimWorld&)> f) { script_ = std::move(f); }
  // The as-applied boom of this job (sections left to right, lateral + to the left).
  record::BoomGeometry record_boom(const control::NozzleModel& nozzle) const;
  // Resume: paints the planner's coverage from polygons already recorded (projected CRS), so
  // the planner treats that ground as covered. Returns the cells painted.
  std::size_t paint_resumed(const std::vector<record::Polygon>& projected);

  // Two sprayers, one field: every fix, the quads this rig's planner painted go out through
  // `out` (a host thread publishes them on DDS) and the other rigs' segments come in through
  // `in`; the planner treats them as covered one fix period late. lockstep_peers > 0: simulated
  // time waits (at most wait_timeout_s of wall time without progress) until that many peers'
  // coverage is complete up to then, so two simulations see each other exactly as in real time.
  using SegmentQueue = moodycamel::ReaderWriterQueue<field::CoverageSegment>;
  void set_coverage_share(SegmentQueue* out, SegmentQueue* in, const std::string& rig_id, int lockstep_peers,
                          double wait_timeout_s = 20.0);
  nlohmann::json share_report() const;
  // The true antenna track (local frame, every 20 ms) and the true coverage as cell runs, for
  // the two-sprayer figures (--truth-out).
  void keep_true_track() { track_.reserve(static_cast<std::size_t>(scenario_.duration_s / 0.02) + 16); keep_track_ = true; }
  void write_truth_json(const std::string& path) const;

 private:
  void fix(double t_s, ControlLoop& loop);
  const field::io::Job& job_;
  sim::Scenario scenario_;
  can::VirtualCanBus& hub_;
  sim::SimWorld world_;
  field::Route route_;
  field::BoomFootprint boom_;
  field::SectionPlanner planner_;
  field::CoverageMap coverage_;
  std::unique_ptr<field::FieldTruth> truth_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int64_t t0_ns_ = 0;
  bool started_ = false;
  double next_fix_s_ = 0.0, next_truth_s_ = 0.0;
  bool have_fix_ = false;
  field::Fix last_fix_{};
  uint32_t seq_ = 0x20000000u;  // numbered apart from DDS and scenario commands
  field::RoutePose pose_{};
  std::vector<double> fractions_;
  uint64_t commands_sent_ = 0, fixes_ = 0;
  double total_nozzles_ = 0.0;
  // SectionFeedback as it came since the last fix (t, mask), for painting between fixes.
  std::vector<std::pair<double, field::SectionMask>> feedback_;
  field::SectionMask feedback_mask_at_last_fix_ = 0;
  double next_feedback_s_ = 0.0;
  RecordQueue* record_q_ = nullptr;  // --record
  double record_t0_s_ = 0.0;
  int record_fix_quality_ = 0;
  uint64_t record_dropped_ = 0;
  RecordFaultQueue* record_faults_q_ = nullptr;
  uint32_t last_active_faults_ = 0;
  std::function<void(double, sim::SimWorld&)> script_;
  // two sprayers, one field
  void share(double t_s, std::vector<field::SwathQuad>&& quads);
  SegmentQueue* share_out_ = nullptr;
  SegmentQueue* share_in_ = nullptr;
  std::unique_ptr<field::PeerCoverage> peers_;
  std::string rig_id_;
  int lockstep_peers_ = 0;
  double wait_timeout_s_ = 20.0, waited_s_ = 0.0;
  uint64_t lockstep_timeouts_ = 0, segments_in_ = 0, segments_out_ = 0;
  std::vector<field::SwathQuad> painted_;
  bool keep_track_ = false;
  double next_track_s_ = 0.0;
  std::vector<field::TrackSample> track_;
};

}  // namespace spray::daemon
