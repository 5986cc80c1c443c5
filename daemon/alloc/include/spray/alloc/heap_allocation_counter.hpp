#pragma once
// Counts heap allocations made by threads that opted in (the real-time loop), to prove the
// "no allocation after init" rule at run time. A leaf: it depends on nothing of the project, so
// the control, sim and driver tests use it as well as the daemon. The counting hooks (replacement global operator
// new/delete and glibc malloc/calloc/realloc/free) live in the OBJECT library spray_alloc_counter
// (daemon/alloc/), which must be linked into the executable; without it hooks_linked() is false
// and every count stays 0. All functions here are lock-free, allocation-free and noexcept.
#include <cstdint>

namespace spray::alloc {

class HeapAllocationCounter {
 public:
  // Opt the calling thread in / out. Call track_this_thread() on the loop thread after its
  // initialisation and before the first cycle.
  static void track_this_thread() noexcept;
  static void untrack_this_thread() noexcept;
  static bool this_thread_tracked() noexcept;

  // Totals over all tracked threads since start (or reset()).
  static uint64_t loop_allocations() noexcept;
  static uint64_t loop_deallocations() noexcept;
  // The calling thread's own counts (while it was tracked).
  static uint64_t this_thread_allocations() noexcept;

  // True when spray_alloc_counter is linked in, i.e. counts are meaningful.
  static bool hooks_linked() noexcept;
  // True when malloc/calloc/realloc/free are counted too (glibc, not under a sanitizer).
  static bool malloc_hooked() noexcept;
  static void reset() noexcept;  // totals only (tests)

  // Called by the hooks in spray_alloc_counter; not for other callers.
  static void on_allocation() noexcept;
  static void on_deallocation() noexcept;
};

}  // namespace spray::alloc
