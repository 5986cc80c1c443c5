#include "spray/daemon/process_stats.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>

namespace spray::daemon {

namespace {

int64_t to_ns(const timeval& tv) noexcept {
  return static_cast<int64_t>(tv.tv_sec) * 1'000'000'000 + static_cast<int64_t>(tv.tv_usec) * 1'000;
}

CpuSample sample(int who) noexcept {
  CpuSample s;
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  s.wall_ns = static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  rusage ru{};
  if (getrusage(who, &ru) == 0) {
    s.user_ns = to_ns(ru.ru_utime);
    s.system_ns = to_ns(ru.ru_stime);
  }
  return s;
}

}  // namespace

CpuSample sample_process_cpu() noexcept { return sample(RUSAGE_SELF); }
CpuSample sample_thread_cpu() noexcept { return sample(RUSAGE_THREAD); }

double cpu_percent(const CpuSample& from, const CpuSample& to) noexcept {
  const int64_t wall = to.wall_ns - from.wall_ns;
  if (wall <= 0) return 0.0;
  return 100.0 * static_cast<double>(to.cpu_ns() - from.cpu_ns()) / static_cast<double>(wall);
}

int64_t max_rss_kib() noexcept {
  rusage ru{};
  return getrusage(RUSAGE_SELF, &ru) == 0 ? static_cast<int64_t>(ru.ru_maxrss) : -1;
}

int64_t current_rss_kib() noexcept {
  // statm: size resident shared ... in pages; fopen/fscanf are fine off the RT path.
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  long size_pages = 0, resident_pages = 0;
  const int n = std::fscanf(f, "%ld %ld", &size_pages, &resident_pages);
  std::fclose(f);
  if (n != 2) return -1;
  const long page = sysconf(_SC_PAGESIZE);
  return static_cast<int64_t>(resident_pages) * (page > 0 ? page : 4096) / 1024;
}

}  // namespace spray::daemon
