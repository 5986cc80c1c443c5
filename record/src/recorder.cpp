#include "spray/record/recorder.hpp"

#include <fmt/format.h>

#include <utility>

#include "spray/record/job_record.hpp"

namespace spray::record {

namespace {
int fix_rank(int gga) noexcept {
  switch (gga) {
    case 4: return 4;
    case 5: return 3;
    case 2: return 2;
    case 1: return 1;
    default: return 0;
  }
}
}  // namespace

Recorder::Recorder(GpkgStore& store, BoomGeometry boom, JobInfo job, double interval_s, int required_fix)
    : store_(store),
      job_(std::move(job)),
      agg_(std::move(boom), job_.id, job_.rig_id, interval_s),
      required_fix_(required_fix) {}

int Recorder::consume(const AsAppliedSample& s) {
  int n = 0;
  if (agg_.add(s)) n = store_.write(agg_.take());
  written_ += n;
  // GGA quality ranks 4 RTK fixed > 5 RTK float > 2 DGPS > 1 GPS: a better fix than required is ok.
  const bool ok = fix_rank(s.fix_quality) >= fix_rank(required_fix_);
  const bool was_ok = last_fix_ >= 0 && fix_rank(last_fix_) >= fix_rank(required_fix_);
  if (!ok && was_ok)
    store_.write_fault(job_.id, {s.t_s, "gnss_fix_degraded",
                                 fmt::format("GNSS fix quality {} below the required {}", s.fix_quality, required_fix_)});
  if (ok && last_fix_ >= 0 && !was_ok)
    store_.write_fault(job_.id, {s.t_s, "gnss_fix_restored", fmt::format("GNSS fix back to {}", s.fix_quality)});
  last_fix_ = s.fix_quality;
  return n;
}

nlohmann::json Recorder::finish() {
  agg_.flush();
  written_ += store_.write(agg_.take());
  return finish_job(store_, job_);
}

}  // namespace spray::record
