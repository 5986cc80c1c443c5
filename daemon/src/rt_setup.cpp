#include "spray/daemon/rt_setup.hpp"

#include <alloca.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

namespace spray::daemon {

namespace {

std::size_t page_size() {
  const long ps = sysconf(_SC_PAGESIZE);
  return ps > 0 ? static_cast<std::size_t>(ps) : 4096;
}

const char* errno_name(int err) {
  switch (err) {
    case EPERM: return "EPERM";
    case EINVAL: return "EINVAL";
    case ENOMEM: return "ENOMEM";
    case EAGAIN: return "EAGAIN";
    case ESRCH: return "ESRCH";
    default: return "error";
  }
}

// Fail or degrade: one place for the allow_non_rt decision.
void degrade_or_throw(const RtSettings& s, RtReport& report, const std::string& problem,
                      const std::string& consequence) {
  if (!s.allow_non_rt) throw RtSetupError(problem);
  report.warnings.push_back(problem + "; continuing " + consequence +
                            " because loop.allow_non_rt = true (latency not guaranteed)");
}

void apply_fifo(const RtSettings& s, RtReport& report) {
  sched_param param{};
  param.sched_priority = s.priority;
  // On Linux pid 0 means the calling thread, not the whole process.
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
    report.fifo = true;
    report.priority = s.priority;
    return;
  }
  const int err = errno;
  rlimit rl{};
  std::string limit = "unknown";
  if (getrlimit(RLIMIT_RTPRIO, &rl) == 0) {
    limit = rl.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(rl.rlim_cur);
  }
  const std::string problem = fmt::format(
      "SCHED_FIFO priority {} not permitted ({}: {}; RLIMIT_RTPRIO is {}): run as a user with "
      "CAP_SYS_NICE / LimitRTPRIO={} or set loop.allow_non_rt = true",
      s.priority, errno_name(err), std::strerror(err), limit, s.priority);
  degrade_or_throw(s, report, problem, "at normal priority (SCHED_OTHER)");
}

void apply_affinity(const RtSettings& s, RtReport& report) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(s.cpu_affinity), &set);
  const int err = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (err == 0) {
    report.cpu = s.cpu_affinity;
    return;
  }
  // A CPU that does not exist (or is not in our cpuset) is a configuration error, not a
  // permission problem: never degrade silently to "anywhere".
  throw RtSetupError(fmt::format("loop.cpu = {} cannot be applied ({}: {}); this machine "
                                 "has {} online CPUs (0..{})",
                                 s.cpu_affinity, errno_name(err), std::strerror(err),
                                 sysconf(_SC_NPROCESSORS_ONLN), sysconf(_SC_NPROCESSORS_ONLN) - 1));
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitizerShadowMemory = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitizerShadowMemory = true;
#else
constexpr bool kSanitizerShadowMemory = false;
#endif
#else
constexpr bool kSanitizerShadowMemory = false;
#endif

void apply_memory_lock(const RtSettings& s, RtReport& report) {
  if (!memory_lock_possible_in_this_build()) {
    degrade_or_throw(s, report, "sanitizer build: mlockall would lock the sanitizer's shadow memory",
                     "with pageable memory");
    return;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report.memory_locked = true;
    return;
  }
  const int err = errno;
  const std::string problem = fmt::format(
      "mlockall(MCL_CURRENT|MCL_FUTURE) failed ({}: {}): run with CAP_IPC_LOCK or "
      "LimitMEMLOCK=infinity, or set loop.lock_memory = false / loop.allow_non_rt = true",
      errno_name(err), std::strerror(err));
  degrade_or_throw(s, report, problem, "with pageable memory");
}

void tune_malloc(RtReport& report) {
  // Freed memory stays in the heap (no trim), and large blocks come from the heap rather than a
  // fresh mmap, so the pre-faulted, locked pages are reused instead of faulted in per cycle.
  const bool trim = mallopt(M_TRIM_THRESHOLD, -1) == 1;
  const bool mmap = mallopt(M_MMAP_MAX, 0) == 1;
  report.malloc_tuned = trim && mmap;
  if (!report.malloc_tuned) report.warnings.push_back("mallopt(M_TRIM_THRESHOLD/M_MMAP_MAX) failed");
}

// noinline so the alloca'd region is really below the caller's frame.
[[gnu::noinline]] void prefault_stack(std::size_t bytes, std::size_t page) {
  // alloca rather than a VLA (not C++) or a fixed array (size is configuration).
  auto* region = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += page) region[i] = 0;
  region[bytes - 1] = 0;
}

std::size_t thread_stack_size() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  std::size_t size = 0;
  pthread_attr_getstacksize(&attr, &size);
  pthread_attr_destroy(&attr);
  return size;
}

void prefault_heap(std::size_t bytes, std::size_t page, RtReport& report) {
  auto* block = static_cast<volatile unsigned char*>(std::malloc(bytes));
  if (block == nullptr) {
    report.warnings.push_back(fmt::format("could not pre-fault {} heap bytes (malloc failed)", bytes));
    return;
  }
  for (std::size_t i = 0; i < bytes; i += page) block[i] = 0;
  // With M_TRIM_THRESHOLD = -1 the pages stay mapped (and locked) in the arena after free.
  std::free(const_cast<unsigned char*>(block));
  report.heap_prefaulted_bytes = bytes;
}

}  // namespace

std::string RtReport::summary() const {
  if (!enabled) return "real-time setup disabled (loop.realtime = false)";
  std::string s = fifo ? fmt::format("SCHED_FIFO {}", priority) : std::string("SCHED_OTHER");
  s += cpu >= 0 ? fmt::format(", cpu {}", cpu) : std::string(", cpu any");
  s += memory_locked ? ", memory locked" : ", memory NOT locked";
  s += fmt::format(", prefaulted stack {} KiB heap {} KiB", stack_prefaulted_bytes / 1024,
                   heap_prefaulted_bytes / 1024);
  if (!warnings.empty()) s += fmt::format(", {} warning(s)", warnings.size());
  return s;
}

void validate_rt_settings(const RtSettings& s) {
  if (!s.enabled) return;
  if (s.priority < 1 || s.priority > 99) {
    throw std::invalid_argument(
        fmt::format("loop.priority must be a SCHED_FIFO priority 1..99, got {}", s.priority));
  }
  if (s.cpu_affinity < -1 || s.cpu_affinity >= CPU_SETSIZE) {
    throw std::invalid_argument(fmt::format(
        "loop.cpu must be -1 (no pinning) or a CPU index 0..{}, got {}",
        CPU_SETSIZE - 1, s.cpu_affinity));
  }
  constexpr std::size_t kMaxHeap = std::size_t{1} << 30;
  if (s.prefault_heap_bytes > kMaxHeap) {
    throw std::invalid_argument(fmt::format(
        "loop.prefault_heap_kib must be <= {} (1 GiB), got {}", kMaxHeap / 1024,
        s.prefault_heap_bytes / 1024));
  }
}

RtReport apply_realtime_setup(const RtSettings& s) {
  validate_rt_settings(s);
  RtReport report;
  report.enabled = s.enabled;
  if (!s.enabled) return report;
  const std::size_t page = page_size();

  // Stack size is checked before anything changes, so a bad value leaves the thread untouched.
  if (s.prefault_stack_bytes > 0) {
    const std::size_t stack = thread_stack_size();
    constexpr std::size_t kHeadroom = 64 * 1024;  // our own frames and the callee's
    if (stack != 0 && s.prefault_stack_bytes + kHeadroom > stack) {
      throw std::invalid_argument(fmt::format(
          "loop.prefault_stack_kib = {} does not fit this thread's {} KiB stack (keep it below "
          "{} KiB)", s.prefault_stack_bytes / 1024, stack / 1024, (stack - kHeadroom) / 1024));
    }
  }

  if (s.cpu_affinity >= 0) apply_affinity(s, report);
  apply_fifo(s, report);
  tune_malloc(report);
  if (s.lock_memory) apply_memory_lock(s, report);
  if (s.prefault_stack_bytes > 0) {
    prefault_stack(s.prefault_stack_bytes, page);
    report.stack_prefaulted_bytes = s.prefault_stack_bytes;
  }
  if (s.prefault_heap_bytes > 0) prefault_heap(s.prefault_heap_bytes, page, report);
  return report;
}

bool memory_lock_possible_in_this_build() noexcept { return !kSanitizerShadowMemory; }

}  // namespace spray::daemon
