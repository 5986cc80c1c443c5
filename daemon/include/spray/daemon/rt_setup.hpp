#pragma once
// Real-time set-up of the loop thread, called ON that thread before the loop starts:
// SCHED_FIFO priority, CPU affinity, mlockall, malloc tuned never to return memory to the OS,
// and pre-faulted stack and heap so the first cycles take no page faults. Configuration time:
// may allocate and throw.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace spray::daemon {

struct RtSettings {
  bool enabled = true;               // loop.realtime; false: leave scheduling and memory alone
  int priority = 80;                 // SCHED_FIFO 1..99
  int cpu_affinity = -1;             // loop.cpu: pin the loop thread to this CPU; -1 = none
  bool lock_memory = true;           // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_bytes = 256 * 1024;
  std::size_t prefault_heap_bytes = 8 * 1024 * 1024;
  bool allow_non_rt = false;         // degrade to SCHED_OTHER (with a warning) instead of throwing
};

// What was actually achieved, for the log and the status topic.
struct RtReport {
  bool enabled = false;
  bool fifo = false;                 // SCHED_FIFO achieved
  int priority = 0;                  // achieved FIFO priority (0 when not FIFO)
  int cpu = -1;                      // pinned CPU, -1 when not pinned
  bool memory_locked = false;
  bool malloc_tuned = false;         // M_TRIM_THRESHOLD = -1, M_MMAP_MAX = 0
  std::size_t stack_prefaulted_bytes = 0;
  std::size_t heap_prefaulted_bytes = 0;
  std::vector<std::string> warnings; // each degradation, in words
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

// False in an ASan/TSan build (-DSPRAY_SANITIZE): mlockall would lock the sanitizer's terabytes
// of shadow memory, so memory locking is refused like a missing permission, and the sanitizer's
// allocator ignores mallopt.
bool memory_lock_possible_in_this_build() noexcept;

}  // namespace spray::daemon
