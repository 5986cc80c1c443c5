#pragma once
// CPU use and memory of this process (or the calling thread) for the run report: getrusage and
// CLOCK_MONOTONIC, so CPU % = (user + system time) / wall time over an interval. Off the RT path.
#include <cstdint>

namespace spray::daemon {

struct CpuSample {
  int64_t wall_ns = 0;    // CLOCK_MONOTONIC
  int64_t user_ns = 0;
  int64_t system_ns = 0;
  int64_t cpu_ns() const noexcept { return user_ns + system_ns; }
};

CpuSample sample_process_cpu() noexcept;  // RUSAGE_SELF: all threads
CpuSample sample_thread_cpu() noexcept;   // RUSAGE_THREAD: the calling thread only

// 100 = one core fully busy (a process can exceed 100 on several cores). 0 if no time passed.
double cpu_percent(const CpuSample& from, const CpuSample& to) noexcept;

int64_t max_rss_kib() noexcept;      // peak resident set (ru_maxrss)
int64_t current_rss_kib() noexcept;  // now (/proc/self/statm); -1 if unreadable

// Convenience: CPU % of the process since construction or the last restart().
class ProcessCpuMeter {
 public:
  ProcessCpuMeter() noexcept : start_(sample_process_cpu()) {}
  void restart() noexcept { start_ = sample_process_cpu(); }
  double percent() const noexcept { return cpu_percent(start_, sample_process_cpu()); }

 private:
  CpuSample start_;
};

}  // namespace spray::daemon
