#include "spray/daemon/rt_setup.hpp"

#include <alloca.h>
#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <system_error>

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
    case EACCES: return "EACCES";
    case ENOENT: return "ENOENT";
    case ENODEV: return "ENODEV";
    case EROFS: return "EROFS";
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

// What the loop thread executes or touches, and therefore must never fault on: the program
// (control, drivers, sim), the C, math and C++ runtime and the dynamic loader (lazy PLT binding
// runs there on a first call), their .bss (the nameless mapping right after each), the heap
// (every object the loop uses, the SPSC queues included, was allocated there before the loop
// started: M_MMAP_MAX = 0), the main thread's stack and the loop thread's own stack.
bool in_loop_working_set(std::string_view path, std::string_view exe) {
  if (path == "[heap]" || path == "[stack]" || (!exe.empty() && path == exe)) return true;
  const std::size_t slash = path.rfind('/');
  if (slash == std::string_view::npos) return false;
  const std::string_view base = path.substr(slash + 1);
  for (std::string_view lib : {"libc.so", "libm.so", "libstdc++.so", "libgcc_s.so", "ld-linux"})
    if (base.substr(0, lib.size()) == lib) return true;
  return false;
}

// mlock() (not on-fault) every mapping of the loop's working set: this faults them all in now.
std::size_t lock_loop_working_set(uintptr_t stack_low, uintptr_t stack_high,
                                  std::vector<std::string>& warnings) {
  char exe_buf[PATH_MAX] = {};
  const ssize_t n = readlink("/proc/self/exe", exe_buf, sizeof exe_buf - 1);
  const std::string exe = n > 0 ? std::string(exe_buf, static_cast<std::size_t>(n)) : std::string();
  std::FILE* f = std::fopen("/proc/self/maps", "r");
  if (f == nullptr) {
    warnings.push_back("cannot read /proc/self/maps: the loop's pages are locked on first touch");
    return 0;
  }
  std::size_t locked = 0;
  uintptr_t prev_end = 0;
  bool prev_selected = false;
  char line[PATH_MAX + 128];
  auto lock = [&](uintptr_t lo, uintptr_t hi) {
    if (hi <= lo) return;
    if (mlock(reinterpret_cast<void*>(lo), hi - lo) == 0) {
      locked += hi - lo;
    } else if (warnings.size() < 4) {
      warnings.push_back(fmt::format("mlock of {:#x}-{:#x} failed ({})", lo, hi, std::strerror(errno)));
    }
  };
  while (std::fgets(line, sizeof line, f) != nullptr) {
    unsigned long lo = 0, hi = 0;
    char perms[8] = {};
    int path_at = 0;
    if (std::sscanf(line, "%lx-%lx %7s %*s %*s %*s %n", &lo, &hi, perms, &path_at) < 3) continue;
    std::string_view path(line + path_at);
    while (!path.empty() && (path.back() == '\n' || path.back() == ' ')) path.remove_suffix(1);
    const bool accessible = perms[0] == 'r' || perms[1] == 'w' || perms[2] == 'x';
    bool selected = accessible && in_loop_working_set(path, exe);
    // A library's .bss is the anonymous mapping that starts where its last file mapping ends.
    if (!selected && accessible && path.empty() && prev_selected && lo == prev_end) selected = true;
    if (selected) {
      lock(lo, hi);
    } else if (lo < stack_high && hi > stack_low) {  // the part of this thread's stack mapped
      lock(std::max<uintptr_t>(lo, stack_low), std::min<uintptr_t>(hi, stack_high));
    }
    prev_end = hi;
    prev_selected = selected;
  }
  std::fclose(f);
  return locked;
}

// What is locked, and why. mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT): every page of the
// process, present or future, stays in RAM once touched (never swapped, never reclaimed), but a
// page nobody touches is never loaded: the ~20 MiB of library code the loop never runs (OpenSSL
// and gcrypt under Cyclone and libsystemd, fuzzylite, iceoryx, spdlog) and the unused parts of
// the other threads' stacks cost nothing. Plain mlockall(MCL_CURRENT) would fault in every
// mapped page of every library (26 MiB with DDS). The loop thread itself must never fault, so
// its working set (lock_loop_working_set) is then locked and faulted in whole, its stack
// included. The non-real-time threads may take a first-touch fault; the loop never does.
// Kernels before 4.4 have no MCL_ONFAULT: then everything is faulted in, as before.
void apply_memory_lock(const RtSettings& s, RtReport& report) {
  if (!memory_lock_possible_in_this_build()) {
    degrade_or_throw(s, report, "sanitizer build: mlockall would lock the sanitizer's shadow memory",
                     "with pageable memory");
    return;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) {
    report.memory_locked = true;
    report.lock_on_fault = true;
    pthread_attr_t attr;
    uintptr_t lo = 0, hi = 0;
    if (pthread_getattr_np(pthread_self(), &attr) == 0) {
      void* addr = nullptr;
      std::size_t size = 0;
      pthread_attr_getstack(&attr, &addr, &size);
      pthread_attr_destroy(&attr);
      lo = reinterpret_cast<uintptr_t>(addr);
      hi = lo + size;
    }
    report.working_set_locked_bytes = lock_loop_working_set(lo, hi, report.warnings);
    return;
  }
  if (errno == EINVAL && mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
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

constexpr unsigned char kStackPaint = 0xA5;

// noinline so the alloca'd region is really below the caller's frame. Every byte is painted (not
// just one per page) so that loop_stack_used_bytes() can find the deepest write afterwards.
[[gnu::noinline]] void prefault_stack(std::size_t bytes, RtReport& report) {
  // alloca rather than a VLA (not C++) or a fixed array (size is configuration).
  auto* region = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; ++i) region[i] = kStackPaint;
  if (!kSanitizerShadowMemory) {  // a sanitizer poisons the alloca region once we return
    report.stack_paint_low = reinterpret_cast<uintptr_t>(region);
    report.stack_paint_high = report.stack_paint_low + bytes;
  }
}

uintptr_t thread_stack_top() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* addr = nullptr;
  std::size_t size = 0;
  pthread_attr_getstack(&attr, &addr, &size);
  pthread_attr_destroy(&attr);
  return reinterpret_cast<uintptr_t>(addr) + size;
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
  s += memory_locked ? (lock_on_fault ? fmt::format(", memory locked (on fault; loop working set "
                                                    "{} KiB faulted in)", working_set_locked_bytes / 1024)
                                      : std::string(", memory locked"))
                     : std::string(", memory NOT locked");
  s += fmt::format(", prefaulted stack {} KiB heap {} KiB", stack_prefaulted_bytes / 1024,
                   heap_prefaulted_bytes / 1024);
  s += cpu_dma_latency_us >= 0 ? fmt::format(", cpu_dma_latency {} us", cpu_dma_latency_us)
                               : std::string(", no cpu_dma_latency request");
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
    prefault_stack(s.prefault_stack_bytes, report);
    report.stack_prefaulted_bytes = s.prefault_stack_bytes;
    report.stack_top = thread_stack_top();
  }
  if (s.prefault_heap_bytes > 0) prefault_heap(s.prefault_heap_bytes, page, report);
  return report;
}

CpuLatencyRequest::CpuLatencyRequest(int latency_us, const std::string& device,
                                     std::vector<std::string>& warnings) {
  if (latency_us < 0) return;
  const int fd = ::open(device.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    warnings.push_back(fmt::format(
        "cannot open {} ({}: {}): CPU idle states are left to the system, so wake-up latency is "
        "higher; grant the device (systemd/spray-rigd.service) or set loop.cpu_dma_latency_us = -1",
        device, errno_name(err), std::strerror(err)));
    return;
  }
  // The kernel takes a binary 32-bit value (a hex string is accepted too); the request stands
  // until the file is closed.
  const int32_t value = latency_us;
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    const int err = errno;
    ::close(fd);
    warnings.push_back(fmt::format("writing {} us to {} failed ({}: {}): no PM QoS request held",
                                   latency_us, device, errno_name(err), std::strerror(err)));
    return;
  }
  fd_ = fd;
  latency_us_ = latency_us;
}

void CpuLatencyRequest::release() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  latency_us_ = -1;
}

CpuLatencyRequest::~CpuLatencyRequest() { release(); }

CpuLatencyRequest::CpuLatencyRequest(CpuLatencyRequest&& o) noexcept
    : fd_(o.fd_), latency_us_(o.latency_us_) {
  o.fd_ = -1;
  o.latency_us_ = -1;
}

CpuLatencyRequest& CpuLatencyRequest::operator=(CpuLatencyRequest&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    latency_us_ = o.latency_us_;
    o.fd_ = -1;
    o.latency_us_ = -1;
  }
  return *this;
}

bool memory_lock_possible_in_this_build() noexcept { return !kSanitizerShadowMemory; }

ProcessMemoryReport prepare_process_memory(const RtSettings& s) {
  ProcessMemoryReport r;
  // One arena: the threads that allocate (main, io, Cyclone's) do so at start-up and at a few
  // hundred Hz at most, so arena contention costs nothing measurable, while each extra arena is
  // a 64 MiB reservation (locked by mlockall) plus its own never-trimmed free lists. The loop
  // thread does not allocate at all. glibc's per-thread tcache (a few KiB) stays.
  r.single_arena = mallopt(M_ARENA_MAX, 1) == 1;
  if (!r.single_arena) r.warnings.push_back("mallopt(M_ARENA_MAX, 1) failed");
  // As in apply_realtime_setup, but before the queues and buffers are allocated: they land in
  // the heap (which the loop's working-set lock covers), not in mmaps of their own.
  RtReport ignored;
  tune_malloc(ignored);
  for (auto& w : ignored.warnings) r.warnings.push_back(std::move(w));
  if (kSanitizerShadowMemory) return r;
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) return r;
  const std::size_t page = page_size();
  const std::size_t bytes =
      (std::max<std::size_t>(s.thread_stack_bytes, PTHREAD_STACK_MIN) + page - 1) / page * page;
  if (const int err = pthread_attr_setstacksize(&attr, bytes); err != 0) {
    r.warnings.push_back(fmt::format("default thread stack {} KiB refused ({})", bytes / 1024,
                                     std::strerror(err)));
  } else if (const int err2 = pthread_setattr_default_np(&attr); err2 != 0) {
    r.warnings.push_back(fmt::format("pthread_setattr_default_np failed ({})", std::strerror(err2)));
  } else {
    r.default_stack_bytes = bytes;
  }
  pthread_attr_destroy(&attr);
  return r;
}

namespace {
struct ThreadStart {
  std::string name;
  std::function<void()> body;
};

extern "C" void* sized_thread_entry(void* arg) {
  std::unique_ptr<ThreadStart> start(static_cast<ThreadStart*>(arg));
  // Linux thread names are at most 15 characters; longer ones are cut, not refused.
  const std::string name = start->name.substr(0, 15);
  pthread_setname_np(pthread_self(), name.c_str());
  start->body();
  return nullptr;
}
}  // namespace

SizedThread::SizedThread(std::string name, std::size_t stack_bytes, std::function<void()> body) {
  const std::size_t page = page_size();
  std::size_t bytes = std::max<std::size_t>(stack_bytes, PTHREAD_STACK_MIN);
  if (kSanitizerShadowMemory) bytes = std::max(bytes, kSanitizerMinStackBytes);
  bytes = (bytes + page - 1) / page * page;
  pthread_attr_t attr;
  if (const int err = pthread_attr_init(&attr); err != 0)
    throw std::system_error(err, std::generic_category(), "pthread_attr_init");
  int err = pthread_attr_setstacksize(&attr, bytes);
  auto start = std::make_unique<ThreadStart>(ThreadStart{std::move(name), std::move(body)});
  if (err == 0) err = pthread_create(&thread_, &attr, sized_thread_entry, start.get());
  pthread_attr_destroy(&attr);
  if (err != 0)
    throw std::system_error(err, std::generic_category(),
                            fmt::format("cannot start thread '{}' with a {} KiB stack", start->name,
                                        bytes / 1024));
  (void)start.release();  // owned by the thread now
  started_ = true;
  stack_bytes_ = bytes;
}

SizedThread::~SizedThread() {
  if (started_) pthread_join(thread_, nullptr);
}

SizedThread::SizedThread(SizedThread&& o) noexcept
    : thread_(o.thread_), started_(o.started_), stack_bytes_(o.stack_bytes_) {
  o.started_ = false;
}

SizedThread& SizedThread::operator=(SizedThread&& o) noexcept {
  if (this != &o) {
    if (started_) pthread_join(thread_, nullptr);
    thread_ = o.thread_;
    started_ = o.started_;
    stack_bytes_ = o.stack_bytes_;
    o.started_ = false;
  }
  return *this;
}

void SizedThread::join() {
  if (!started_) return;
  started_ = false;
  if (const int err = pthread_join(thread_, nullptr); err != 0)
    throw std::system_error(err, std::generic_category(), "pthread_join");
}

int64_t loop_stack_used_bytes(const RtReport& r) noexcept {
  if (r.stack_paint_low == 0 || r.stack_paint_high <= r.stack_paint_low || r.stack_top == 0)
    return -1;
  // The loop's frames overwrite the paint from the top down; the first byte that is not paint,
  // scanning up from the bottom, is the deepest the stack went.
  const auto* p = reinterpret_cast<const volatile unsigned char*>(r.stack_paint_low);
  const std::size_t n = r.stack_paint_high - r.stack_paint_low;
  std::size_t i = 0;
  while (i < n && p[i] == kStackPaint) ++i;
  return static_cast<int64_t>(r.stack_top - (r.stack_paint_low + i));
}

int64_t proc_status_kib(std::string_view field) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return -1;
  char line[256];
  int64_t value = -1;
  while (std::fgets(line, sizeof line, f) != nullptr) {
    const std::string_view l(line);
    if (l.size() > field.size() && l.substr(0, field.size()) == field && l[field.size()] == ':') {
      long long kib = -1;
      if (std::sscanf(line + field.size() + 1, "%lld", &kib) == 1) value = kib;
      break;
    }
  }
  std::fclose(f);
  return value;
}

}  // namespace spray::daemon
