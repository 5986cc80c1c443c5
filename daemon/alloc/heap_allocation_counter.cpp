#include "spray/alloc/heap_allocation_counter.hpp"

#include <atomic>

// Defined (strongly) by daemon/alloc/alloc_counter_hooks.cpp; a weak reference so spray_daemon
// links without the hooks and can tell whether they are there.
extern "C" [[gnu::weak]] const int spray_alloc_counter_hooks_linked;
extern "C" [[gnu::weak]] const int spray_alloc_counter_malloc_hooked;

namespace spray::alloc {

namespace {
// Trivially constant-initialised thread_locals in the executable: access is a plain TLS load,
// no __tls_get_addr and no lazy init, so it is safe inside malloc itself.
// initial-exec: even from -fPIC objects the access never goes through __tls_get_addr (which can
// allocate on first use in a dlopen'ed module).
[[gnu::tls_model("initial-exec")]] thread_local bool t_tracked = false;
[[gnu::tls_model("initial-exec")]] thread_local uint64_t t_allocations = 0;
std::atomic<uint64_t> g_allocations{0};
std::atomic<uint64_t> g_deallocations{0};
static_assert(std::atomic<uint64_t>::is_always_lock_free);
}  // namespace

void HeapAllocationCounter::track_this_thread() noexcept { t_tracked = true; }
void HeapAllocationCounter::untrack_this_thread() noexcept { t_tracked = false; }
bool HeapAllocationCounter::this_thread_tracked() noexcept { return t_tracked; }

uint64_t HeapAllocationCounter::loop_allocations() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}
uint64_t HeapAllocationCounter::loop_deallocations() noexcept {
  return g_deallocations.load(std::memory_order_relaxed);
}
uint64_t HeapAllocationCounter::this_thread_allocations() noexcept { return t_allocations; }

bool HeapAllocationCounter::hooks_linked() noexcept {
  return &spray_alloc_counter_hooks_linked != nullptr;
}

bool HeapAllocationCounter::malloc_hooked() noexcept {
  return &spray_alloc_counter_malloc_hooked != nullptr;
}

void HeapAllocationCounter::reset() noexcept {
  g_allocations.store(0, std::memory_order_relaxed);
  g_deallocations.store(0, std::memory_order_relaxed);
}

void HeapAllocationCounter::on_allocation() noexcept {
  if (!t_tracked) return;
  ++t_allocations;
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}

void HeapAllocationCounter::on_deallocation() noexcept {
  if (!t_tracked) return;
  g_deallocations.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace spray::alloc
