#include "spray/record/recorder.hpp"

#include <fmt/format.h>

#include <utility>

#include "spray/record/job_record.hpp"

namespace spray::record {

Recorder::Recorder(GpkgStore& store, BoomGeometry boom, JobInfo job, double interval_s, int required_fix)
    : store_(store),
      job_(std::move(job)),
      agg_(std::move(boom), job_.id, job_.rig_id, interval_s),
      required_fix_(required_fix) {}

int Recorder::consume(const AsAppliedSample& s) {
  int n = 0;
  if (agg_.add(s)) n = store_.write(agg_.take());
  written_ += n;
  // GGA quality: 4 RTK fixed is the best; any other value is below it.
  const bool ok = s.fix_quality == required_fix_;
  if (!ok && last_fix_ == required_fix_)
    store_.write_fault(job_.id, {s.t_s, "gnss_fix_degraded",
                                 fmt::format("GNSS fix quality {} below the required {}", s.fix_quality, required_fix_)});
  if (ok && last_fix_ >= 0 && last_fix_ != required_fix_)
    store_.write_fault(job_.id, {s.t_s, "gnss_fix_restored", fmt::format("GNSS fix back to {}", required_fix_)});
  last_fix_ = s.fix_quality;
  return n;
}

nlohmann::json Recorder::finish() {
  agg_.flush();
  written_ += store_.write(agg_.take());
  return finish_job(store_, job_);
}

}  // namespace spray::record
