#pragma once
// Real-time set-up of the loop thread, called ON that thread before the loop starts:
// SCHED_FIFO priority, CPU affinity, mlockall, malloc tuned never to return memory to the OS,
// and pre-faulted stack and heap so the first cycles take no page faults. Configuration time:
// may allocate and throw.
#include <pthread.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace spray::daemon {

struct RtSettings {
  bool enabled = true;               // loop.realtime; false: leave scheduling and memory alone
  int priority = 80;                 // SCHED_FIFO 1..99
  int cpu_affinity = -1;             // loop.cpu: pin the loop thread to this CPU; -1 = none
  bool lock_memory = true;           // mlockall(MCL_CURRENT | MCL_FUTURE)
  // What the loop touches before its first cycle (see rt_setup.cpp for the sizing).
  std::size_t prefault_stack_bytes = 64 * 1024;
  std::size_t prefault_heap_bytes = 1024 * 1024;
  // Whole stacks, every page of which mlockall makes resident: the loop thread's, and every
  // other thread's (io worker, watchdog, Cyclone's, and the process default for any thread
  // created without attributes).
  std::size_t loop_stack_bytes = 256 * 1024;
  std::size_t thread_stack_bytes = 256 * 1024;
  bool allow_non_rt = false;         // degrade to SCHED_OTHER (with a warning) instead of throwing
  // PM QoS: a /dev/cpu_dma_latency request held while the loop runs (CpuLatencyRequest);
  // negative: no request.
  int cpu_dma_latency_us = 0;
  std::string cpu_dma_latency_device = "/dev/cpu_dma_latency";
};

// What was actually achieved, for the log and the status topic.
struct RtReport {
  bool enabled = false;
  bool fifo = false;                 // SCHED_FIFO achieved
  int priority = 0;                  // achieved FIFO priority (0 when not FIFO)
  int cpu = -1;                      // pinned CPU, -1 when not pinned
  bool memory_locked = false;
  bool lock_on_fault = false;        // MCL_ONFAULT: untouched pages are not loaded (rt_setup.cpp)
  std::size_t working_set_locked_bytes = 0;  // the loop's mappings, faulted in and locked
  bool malloc_tuned = false;         // M_TRIM_THRESHOLD = -1, M_MMAP_MAX = 0
  std::size_t stack_prefaulted_bytes = 0;
  std::size_t heap_prefaulted_bytes = 0;
  // The pre-faulted stack region, painted so that loop_stack_used_bytes() can tell how deep the
  // loop went (0/0: not painted, e.g. in a sanitizer build).
  uintptr_t stack_paint_low = 0, stack_paint_high = 0, stack_top = 0;
  std::vector<std::string> warnings; // each degradation, in words
  int cpu_dma_latency_us = -1;       // PM QoS request held while the loop ran; -1: none
  std::string summary() const;       // one line
};

// A real-time requirement that could not be met and allow_non_rt is false.
class RtSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws std::invalid_argument naming the [loop] key (loop.priority, loop.cpu, ...) out of range.
void validate_rt_settings(const RtSettings& settings);

// Validates, then applies to the calling thread. Throws RtSetupError (see allow_non_rt).
RtReport apply_realtime_setup(const RtSettings& settings);

// A PM QoS CPU-latency request: while this object lives, the kernel keeps every CPU out of idle
// states whose exit latency exceeds the value (0: no deep idle at all), as cyclictest does. A
// wake from a deep C-state costs tens of microseconds, which the loop would otherwise pay every
// cycle. The request lasts as long as the file stays open. Never throws: a missing or refused
// device is a warning with the reason (the loop runs anyway, with the idle states the machine
// picks). Not copyable; moving hands the request over.
class CpuLatencyRequest {
 public:
  CpuLatencyRequest() = default;
  // latency_us < 0: no request (no warning).
  CpuLatencyRequest(int latency_us, const std::string& device, std::vector<std::string>& warnings);
  ~CpuLatencyRequest();
  CpuLatencyRequest(CpuLatencyRequest&& other) noexcept;
  CpuLatencyRequest& operator=(CpuLatencyRequest&& other) noexcept;
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;
  bool held() const noexcept { return fd_ >= 0; }
  int latency_us() const noexcept { return held() ? latency_us_ : -1; }

 private:
  void release() noexcept;
  int fd_ = -1;
  int latency_us_ = -1;
};

// Process-wide memory set-up, on the main thread BEFORE any other thread exists (the DDS
// participant, the io worker and the loop thread all come later):
// - one malloc arena (M_ARENA_MAX = 1): glibc would give each thread that mallocs its own arena,
//   64 MiB of address space each, which mlockall would lock (VmLck) and partly fault in;
// - the default stack of threads created without attributes (pthread_setattr_default_np) is
//   settings.thread_stack_bytes instead of RLIMIT_STACK (8 MiB).
// Leaves the stack default alone in a sanitizer build (its frames are several times larger).
struct ProcessMemoryReport {
  bool single_arena = false;
  std::size_t default_stack_bytes = 0;  // 0: left at the system default
  std::vector<std::string> warnings;
};
ProcessMemoryReport prepare_process_memory(const RtSettings& settings);

// A joinable, named thread with an explicit stack size (std::thread can set neither). Under a
// sanitizer the stack is at least kSanitizerMinStackBytes. Throws std::system_error when the
// thread cannot be created. The destructor joins.
class SizedThread {
 public:
  static constexpr std::size_t kSanitizerMinStackBytes = 4u << 20;
  SizedThread() = default;
  SizedThread(std::string name, std::size_t stack_bytes, std::function<void()> body);
  ~SizedThread();
  SizedThread(SizedThread&& other) noexcept;
  SizedThread& operator=(SizedThread&& other) noexcept;
  SizedThread(const SizedThread&) = delete;
  SizedThread& operator=(const SizedThread&) = delete;
  bool joinable() const noexcept { return started_; }
  void join();
  std::size_t stack_bytes() const noexcept { return stack_bytes_; }

 private:
  pthread_t thread_{};
  bool started_ = false;
  std::size_t stack_bytes_ = 0;
};

// How deep the loop thread's stack went since apply_realtime_setup() painted it: bytes from the
// top of the stack to the deepest byte written. -1 when not painted; the pre-faulted size when
// the loop went deeper than the painted region (a lower bound then).
int64_t loop_stack_used_bytes(const RtReport& report) noexcept;

// A "Vm...:  N kB" field of /proc/self/status (VmHWM, VmLck, VmRSS, ...) in KiB; -1 if absent.
// Off the RT path (reads a file).
int64_t proc_status_kib(std::string_view field);

// False in an ASan/TSan build (-DSPRAY_SANITIZE): mlockall would lock the sanitizer's terabytes
// of shadow memory, so memory locking is refused like a missing permission, and the sanitizer's
// allocator ignores mallopt.
bool memory_lock_possible_in_this_build() noexcept;

}  // namespace spray::daemon
