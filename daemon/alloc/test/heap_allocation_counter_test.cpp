// Needs spray_alloc_counter linked into this test binary (daemon/alloc/).
#include "spray/alloc/heap_allocation_counter.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

using spray::alloc::HeapAllocationCounter;

namespace {
// Keep the compiler from eliding a new/delete pair.
template <typename T>
void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

struct alignas(64) CacheLine {
  char bytes[64];
};
}  // namespace

TEST(HeapAllocationCounter, HooksAreLinkedIntoThisBinary) {
  ASSERT_TRUE(HeapAllocationCounter::hooks_linked())
      << "link spray_alloc_counter (daemon/alloc) into this executable";
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  EXPECT_TRUE(HeapAllocationCounter::malloc_hooked());
#endif
}

TEST(HeapAllocationCounter, CountsEveryFormOnATrackedThread) {
  HeapAllocationCounter::reset();
  uint64_t thread_count = 0;
  std::thread t([&] {
    HeapAllocationCounter::track_this_thread();
    int* a = new int(1);                                   // 1
    escape(a);
    delete a;
    int* b = new int[8];                                   // 2
    escape(b);
    delete[] b;
    int* c = new (std::nothrow) int(3);                    // 3
    escape(c);
    delete c;
    auto* d = new CacheLine;                               // 4 (aligned new)
    escape(d);
    delete d;
    void* m = std::malloc(100);                            // 5
    escape(m);
    m = std::realloc(m, 10'000);                           // 6
    escape(m);
    std::free(m);
    void* z = std::calloc(4, 16);                          // 7
    escape(z);
    std::free(z);
    thread_count = HeapAllocationCounter::this_thread_allocations();
    HeapAllocationCounter::untrack_this_thread();
  });
  t.join();
  const bool c_too = HeapAllocationCounter::malloc_hooked();
  EXPECT_EQ(thread_count, c_too ? 7u : 4u);
  EXPECT_EQ(HeapAllocationCounter::loop_allocations(), c_too ? 7u : 4u);
  EXPECT_EQ(HeapAllocationCounter::loop_deallocations(), c_too ? 6u : 4u);
}

TEST(HeapAllocationCounter, AThreadThatDoesNotAllocateReadsZero) {
  HeapAllocationCounter::reset();
  std::vector<double> buffer;
  buffer.reserve(1024);  // init-time allocation, before tracking
  std::thread t([&] {
    HeapAllocationCounter::track_this_thread();
    double acc = 0;
    for (int i = 0; i < 1000; ++i) {
      buffer.push_back(i * 0.5);  // within capacity: no allocation
      acc += buffer.back();
    }
    escape(&acc);
    HeapAllocationCounter::untrack_this_thread();
  });
  t.join();
  EXPECT_EQ(HeapAllocationCounter::loop_allocations(), 0u);
  EXPECT_EQ(HeapAllocationCounter::loop_deallocations(), 0u);
}

TEST(HeapAllocationCounter, OtherThreadsAllocationsDoNotCount) {
  HeapAllocationCounter::reset();
  std::atomic<bool> tracked_ready{false}, done{false};
  uint64_t tracked_count = 99;
  std::thread loop([&] {
    HeapAllocationCounter::track_this_thread();
    tracked_ready = true;
    while (!done.load()) std::this_thread::yield();
    tracked_count = HeapAllocationCounter::this_thread_allocations();
  });
  while (!tracked_ready.load()) std::this_thread::yield();
  // Untracked main thread and a third thread allocate plenty meanwhile.
  std::thread other([] {
    for (int i = 0; i < 1000; ++i) {
      auto s = std::make_unique<std::string>(100, 'x');
      escape(s.get());
    }
  });
  for (int i = 0; i < 1000; ++i) {
    auto v = std::make_unique<std::vector<int>>(100);
    escape(v.get());
  }
  other.join();
  done = true;
  loop.join();
  EXPECT_EQ(tracked_count, 0u);
  EXPECT_EQ(HeapAllocationCounter::loop_allocations(), 0u);
  EXPECT_FALSE(HeapAllocationCounter::this_thread_tracked());
}

TEST(HeapAllocationCounter, UntrackStopsCounting) {
  HeapAllocationCounter::reset();
  std::thread t([] {
    HeapAllocationCounter::track_this_thread();
    auto a = std::make_unique<int>(1);
    escape(a.get());
    HeapAllocationCounter::untrack_this_thread();
    auto b = std::make_unique<int>(2);
    escape(b.get());
  });
  t.join();
  EXPECT_EQ(HeapAllocationCounter::loop_allocations(), 1u);
}

TEST(HeapAllocationCounter, FailedThrowingNewStillThrowsBadAlloc) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan aborts on oversized allocations instead of returning null";
#endif
  EXPECT_THROW(
      {
        std::size_t huge = static_cast<std::size_t>(-1) / 2;
        void* p = ::operator new(huge);
        escape(p);
      },
      std::bad_alloc);
  void* q = ::operator new(static_cast<std::size_t>(-1) / 2, std::nothrow);
  EXPECT_EQ(q, nullptr);
}
