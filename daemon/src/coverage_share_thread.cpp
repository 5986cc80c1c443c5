#include "spray/daemon/coverage_share_thread.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace spray::daemon {

CoverageShareThread::CoverageShareThread(std::unique_ptr<CoverageShare> dds, double origin_e, double origin_n,
                                         uint32_t epsg)
    : dds_(std::move(dds)), origin_e_(origin_e), origin_n_(origin_n), epsg_(epsg) {}

CoverageShareThread::~CoverageShareThread() { stop(); }

void CoverageShareThread::start() {
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      pump();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    pump();
  });
}

void CoverageShareThread::pump() {
  field::CoverageSegment s;
  spray_rig_Coverage d;
  while (out_.try_dequeue(s)) {
    // A segment of more runs than a sample holds goes out in several. Only the last says the
    // coverage is complete up to t; the others are 1 us short of it, so a peer in lockstep
    // waits for the last before it plans past t.
    std::size_t first = 0;
    do {
      to_dds(s, first, origin_e_, origin_n_, epsg_, ++seq_, d);
      first += spray_rig_MAX_COVERAGE_QUADS;
      if (first < s.quads.size()) d.t_ns -= 1000;
      if (dds_->publish(d)) ++published_;
    } while (first < s.quads.size());
  }
  std::vector<spray_rig_Coverage> got;
  dds_->take(got);
  for (const auto& g : got) {
    field::CoverageSegment c;
    if (!from_dds(g, origin_e_, origin_n_, epsg_, c)) {
      ++foreign_;
      continue;
    }
    ++received_;
    in_.enqueue(std::move(c));
  }
}

void CoverageShareThread::finish(const std::string& rig_id, const std::string& job_id, double t_s) {
  out_.enqueue(field::CoverageSegment{rig_id, job_id, t_s, true, {}});
  stop();
  dds_->wait_for_acks(2.0);
}

void CoverageShareThread::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace spray::daemon
