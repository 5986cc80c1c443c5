#pragma once
// The writer side of the record, for any host thread that is NOT the real-time loop: feed it the
// samples popped from the loop's SPSC queue; it closes 1 s intervals, commits each closed interval
// in one transaction, and writes GNSS fix drops as job faults. At the end, finish() writes the job
// record. No thread or clock of its own.
#include <nlohmann/json.hpp>

#include "spray/record/as_applied.hpp"
#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"

namespace spray::record {

class Recorder {
 public:
  // job.rig_id must be set (the daemon's rig id when the job file leaves it out).
  Recorder(GpkgStore& store, BoomGeometry boom, JobInfo job, double interval_s = 1.0, int required_fix = 4);

  // Returns the number of records committed by this call (0 while the interval is open).
  int consume(const AsAppliedSample& s);
  // Closes the open interval, commits it, and writes the job record (returned as JSON).
  nlohmann::json finish();
  long written() const noexcept { return written_; }

 private:
  GpkgStore& store_;
  JobInfo job_;
  IntervalAggregator agg_;
  int required_fix_;
  int last_fix_ = -1;
  long written_ = 0;
};

}  // namespace spray::record
