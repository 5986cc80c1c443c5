#pragma once
// Two sprayers, one field, in the --sim co-simulation: the thread that moves coverage segments
// between the co-simulation's queues and the DDS Coverage topic (the loop thread never calls
// DDS). Segments go out in the job's projected CRS (local frame + origin) and come back into
// the local frame; a sample of another CRS is dropped (another field's frame).
#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include <readerwriterqueue/readerwriterqueue.h>

#include "spray/daemon/coverage_conversion.hpp"
#include "spray/dds/coverage_share.hpp"
#include "spray/field/shared_coverage.hpp"

namespace spray::daemon {

class CoverageShareThread {
 public:
  using Queue = moodycamel::ReaderWriterQueue<field::CoverageSegment>;
  CoverageShareThread(std::unique_ptr<CoverageShare> dds, double origin_e, double origin_n, uint32_t epsg);
  ~CoverageShareThread();  // stop()
  Queue& out() noexcept { return out_; }
  Queue& in() noexcept { return in_; }
  void start();
  // Publishes what is left and a `finished` sample for (rig, job), waits (≤ 2 s) for the
  // readers' acknowledgements, and joins.
  void finish(const std::string& rig_id, const std::string& job_id, double t_s);
  void stop();
  uint64_t published() const noexcept { return published_; }
  uint64_t received() const noexcept { return received_; }
  uint64_t foreign_crs() const noexcept { return foreign_; }

 private:
  void pump();
  std::unique_ptr<CoverageShare> dds_;
  double origin_e_, origin_n_;
  uint32_t epsg_;
  Queue out_{4096}, in_{4096};
  std::atomic<bool> stop_{false};
  std::thread thread_;
  uint64_t seq_ = 0, published_ = 0, received_ = 0, foreign_ = 0;
};

}  // namespace spray::daemon
