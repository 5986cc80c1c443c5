#include "spray/record/writer_thread.hpp"

#include <gtest/gtest.h>

#include <readerwriterqueue/readerwriterqueue.h>

#include <atomic>
#include <stdexcept>
#include <vector>

using spray::record::WriterThread;

// What was queued before the stop is all written, even what arrives just before it.
TEST(WriterThread, DrainsEverythingQueuedBeforeTheStop) {
  moodycamel::ReaderWriterQueue<int> q(16);
  std::vector<int> written;
  WriterThread w([&] {
    bool any = false;
    for (int v; q.try_dequeue(v); any = true) written.push_back(v);
    return any;
  });
  for (int i = 0; i < 1000; ++i) q.enqueue(i);
  EXPECT_EQ(w.join(), "");
  ASSERT_EQ(written.size(), 1000u);
  EXPECT_EQ(written.back(), 999);
  EXPECT_EQ(w.join(), "");  // idempotent
}

TEST(WriterThread, TheDrainsFirstErrorEndsItAndJoinReturnsIt) {
  std::atomic<int> calls{0};
  WriterThread w([&]() -> bool {
    ++calls;
    throw std::runtime_error("disk full");
  });
  EXPECT_EQ(w.join(), "disk full");
  EXPECT_EQ(calls.load(), 1);  // not called again, not even for the last drain
}
