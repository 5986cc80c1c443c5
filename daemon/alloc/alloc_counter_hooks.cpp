// Replacement global allocation functions that report to HeapAllocationCounter.
//
// Why an OBJECT library linked into the executable (never into a static or shared library):
// the replacement only works if these definitions are in the program's link before libstdc++'s
// defaults are chosen. From a static archive the linker would pull this object only if something
// referenced a symbol in it first, and libstdc++'s operator new may already have been chosen
// (so the replacement is silently skipped); from a shared library it would change allocation for
// every process loading it. Linking the object files directly into the executable guarantees
// they are in, exactly once.
//
// Coverage: all C++ operator new/new[]/delete/delete[] forms (plain, nothrow, sized, aligned),
// and, on glibc, malloc/calloc/realloc/free (so C libraries such as Cyclone DDS are seen too).
// glibc calls malloc through the PLT, so its own allocations (strdup, fopen, ...) are seen too.
// Not covered: posix_memalign/aligned_alloc/memalign/valloc called directly (they stay glibc's,
// which is why free must forward to the same allocator), and mmap/brk/sbrk used directly.
#include <cstddef>
#include <cstdlib>
#include <new>

#include "spray/alloc/heap_allocation_counter.hpp"

using spray::alloc::HeapAllocationCounter;

extern "C" const int spray_alloc_counter_hooks_linked = 1;

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SPRAY_ALLOC_UNDER_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SPRAY_ALLOC_UNDER_SANITIZER 1
#endif

// Sanitizers own malloc themselves; there only operator new/delete are counted.
#if defined(__GLIBC__) && !defined(SPRAY_ALLOC_UNDER_SANITIZER) && !defined(SPRAY_ALLOC_NO_MALLOC_HOOKS)
#define SPRAY_ALLOC_MALLOC_HOOKS 1
extern "C" const int spray_alloc_counter_malloc_hooked = 1;
// glibc's real allocator entry points, so our malloc can forward without recursion.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}
#define SPRAY_RAW_MALLOC __libc_malloc
#define SPRAY_RAW_FREE __libc_free

extern "C" void* malloc(std::size_t size) {
  HeapAllocationCounter::on_allocation();
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  HeapAllocationCounter::on_allocation();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  HeapAllocationCounter::on_allocation();
  return __libc_realloc(p, size);
}
extern "C" void free(void* p) {
  if (p != nullptr) HeapAllocationCounter::on_deallocation();
  __libc_free(p);
}
#else
#define SPRAY_RAW_MALLOC std::malloc
#define SPRAY_RAW_FREE std::free
#endif

// clang links its sanitizer runtimes statically, with their own operator new/delete in them
// (tools/tsan.sh builds with clang): replacing them too would be a duplicate definition, so
// there nothing is counted (gcc's runtimes are shared libraries and are interposed as usual).
#if !(defined(__clang__) && defined(SPRAY_ALLOC_UNDER_SANITIZER))
namespace {

// operator new counts itself and calls the raw allocator, so one new = one count.
void* allocate(std::size_t size) noexcept {
  HeapAllocationCounter::on_allocation();
  return SPRAY_RAW_MALLOC(size == 0 ? 1 : size);
}

void* allocate_aligned(std::size_t size, std::align_val_t alignment) noexcept {
  HeapAllocationCounter::on_allocation();
  const auto align = static_cast<std::size_t>(alignment);
  if (size == 0) size = 1;
#if defined(SPRAY_ALLOC_MALLOC_HOOKS)
  return __libc_memalign(align, size);
#else
  void* p = nullptr;
  return posix_memalign(&p, align < sizeof(void*) ? sizeof(void*) : align, size) == 0 ? p : nullptr;
#endif
}

void deallocate(void* p) noexcept {
  if (p == nullptr) return;
  HeapAllocationCounter::on_deallocation();
  SPRAY_RAW_FREE(p);
}

// The standard's loop: call the new_handler until it succeeds or there is none.
template <typename Alloc>
void* allocate_or_throw(Alloc alloc) {
  for (;;) {
    if (void* p = alloc()) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

}  // namespace

void* operator new(std::size_t size) {
  return allocate_or_throw([size] { return allocate(size); });
}
void* operator new[](std::size_t size) {
  return allocate_or_throw([size] { return allocate(size); });
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void* operator new(std::size_t size, std::align_val_t al) {
  return allocate_or_throw([size, al] { return allocate_aligned(size, al); });
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return allocate_or_throw([size, al] { return allocate_aligned(size, al); });
}
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return allocate_aligned(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return allocate_aligned(size, al);
}

void operator delete(void* p) noexcept { deallocate(p); }
void operator delete[](void* p) noexcept { deallocate(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete(void* p, std::size_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::size_t) noexcept { deallocate(p); }
void operator delete(void* p, std::align_val_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::align_val_t) noexcept { deallocate(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { deallocate(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { deallocate(p); }
#endif  // not clang with a sanitizer
